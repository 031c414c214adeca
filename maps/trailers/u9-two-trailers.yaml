# Trailer suite (issue 16): the two-trailer car of l7-two-trailers.yaml turns 180 degrees round
# the end of a thin (4 m) divider in a corridor 9 m wide: one continuous forward turn, no cusp;
# the trailers track inside the car's path towards the divider's end. Units: metres and degrees.
nhplan: 1
name: u9-two-trailers
angles: deg
bounds: [0, 0, 40, 24]
vehicle:
  name: car-2-trailers-r4.5
  model: trailers
  wheelbase: 2.6
  min_turning_radius: 4.5
  length: 4.5
  width: 1.8
  rear_overhang: 0.9
  trailers:
    - {hitch: 3.0, length: 3.0, width: 1.6, rear_overhang: 0.7}
    - {hitch: 3.0, length: 3.0, width: 1.6, rear_overhang: 0.7}
obstacles:
  - polygon: [[0, 0], [40, 0], [40, 1], [0, 1]]          # south wall
  - polygon: [[0, 23], [40, 23], [40, 24], [0, 24]]      # north wall
  - polygon: [[39, 1], [40, 1], [40, 23], [39, 23]]      # east wall
  - polygon: [[0, 10], [28, 10], [28, 14], [0, 14]]      # the divider
queries:
  - name: u-turn
    start: [12, 5.5, 0]
    goal: [12, 18.5, 180]
