# A dead-end street 6.5 m wide: too narrow for a U-turn of the default car
# (turning radius 4 m, 1.8 m wide: a U-turn needs about 10 m), so turning round
# takes a three-point turn (or more).
nhplan: 1
name: dead-end
angles: deg
bounds: [0, 0, 27, 8]
vehicle: car
obstacles:
  - polygon: [[0, 0], [27, 0], [27, 0.75], [0, 0.75]]       # south kerb
  - polygon: [[0, 7.25], [27, 7.25], [27, 8], [0, 8]]       # north kerb
  - polygon: [[24, 0.75], [27, 0.75], [27, 7.25], [24, 7.25]]  # the end wall
  - circle: {center: [21.0, 1.6], radius: 0.4}              # a bollard
queries:
  - name: turn-around
    start: [6.0, 2.4, 0]
    goal: [10.0, 5.6, 180]
  - name: turn-at-end
    start: [14.0, 2.4, 0]
    goal: [14.0, 5.6, 180]
