# Trailer suite (issue 16): the tractor with three trailers of l8-three-trailers.yaml in an open
# 60 m x 40 m field (walls only at the edges): move 25 m east and 12 m north, ending heading
# north. The README's earlier known limit: this train got stuck near its goal.
# Units: metres and degrees.
nhplan: 1
name: open-three-trailers
angles: deg
bounds: [0, 0, 60, 40]
vehicle:
  name: tractor-3-trailers
  model: trailers
  wheelbase: 2.5
  min_turning_radius: 4.0
  length: 3.5
  width: 1.6
  rear_overhang: 0.6
  trailers:
    - {hitch: 2.5, length: 2.5, width: 1.5, rear_overhang: 0.6}
    - {hitch: 2.5, length: 2.5, width: 1.5, rear_overhang: 0.6}
    - {hitch: 2.5, length: 2.5, width: 1.5, rear_overhang: 0.6}
obstacles: []
queries:
  - name: across
    start: [15, 10, 0]
    goal: [40, 22, 90]
