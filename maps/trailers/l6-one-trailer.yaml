# Trailer suite (issue 16): a car with one box trailer round an L-shaped corridor only 6 m wide.
# Car: wheelbase 2.7 m, turning radius 4 m; trailer 3.5 m x 1.8 m on a 3.5 m hitch. Start heading
# east on the corridor's axis, goal heading north in the other leg, trailer straight behind.
# A forward turn with no cusp; the trailer cuts the inside corner. Units: metres and degrees.
nhplan: 1
name: l6-one-trailer
angles: deg
bounds: [0, 0, 36, 40]
vehicle:
  name: car-trailer
  model: trailers
  wheelbase: 2.7
  min_turning_radius: 4.0
  length: 4.5
  width: 1.8
  rear_overhang: 0.9
  trailers:
    - {hitch: 3.5, length: 3.5, width: 1.8, rear_overhang: 0.8}
obstacles:
  - polygon: [[0, 0], [36, 0], [36, 2], [0, 2]]          # south wall
  - polygon: [[0, 8], [24, 8], [24, 40], [0, 40]]        # the inside of the L
  - polygon: [[30, 2], [36, 2], [36, 40], [30, 40]]      # east wall
queries:
  - name: corner
    start: [10, 5, 0]
    goal: [27, 30, 90]
