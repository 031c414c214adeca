# Trailer suite (issue 16): a tractor with three short trailers (a baggage or farm train) round
# an L-shaped corridor 8 m wide. Tractor: wheelbase 2.5 m, turning radius 4 m, 3.5 m x 1.6 m;
# trailers 2.5 m x 1.5 m on 2.5 m hitches. The train is 11 m long. Forward turn, no cusp.
# Units: metres and degrees.
nhplan: 1
name: l8-three-trailers
angles: deg
bounds: [0, 0, 40, 42]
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
obstacles:
  - polygon: [[0, 0], [40, 0], [40, 2], [0, 2]]          # south wall
  - polygon: [[0, 10], [28, 10], [28, 42], [0, 42]]      # the inside of the L
  - polygon: [[36, 2], [40, 2], [40, 42], [36, 42]]      # east wall
queries:
  - name: corner
    start: [15, 6, 0]
    goal: [32, 32, 90]
