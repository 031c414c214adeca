# Trailer suite (issue 16): a car towing two trailers round a plain L-shaped corridor 7 m wide,
# the case a new user reported stuck. Car: wheelbase 2.6 m, turning radius 4.5 m; two 3 m
# trailers on 3 m hitches. Start on the corridor's axis heading east, goal in the north leg
# heading north, trailers straight behind at both ends. A forward turn: a driver takes it with
# no cusp. Units: metres and degrees.
nhplan: 1
name: l7-two-trailers
angles: deg
bounds: [0, 0, 40, 40]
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
  - polygon: [[0, 0], [40, 0], [40, 3], [0, 3]]          # south wall
  - polygon: [[0, 10], [25, 10], [25, 40], [0, 40]]      # the inside of the L
  - polygon: [[32, 3], [40, 3], [40, 40], [32, 40]]      # east wall
queries:
  - name: corner
    start: [12, 6.5, 0]
    goal: [28.5, 30, 90]
