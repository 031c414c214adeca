# Trailer suite (issue 16): a car with one trailer through a U-shaped corridor 8 m wide (east
# along the bottom leg, north up the connecting leg, west along the top leg), round a 10 m
# thick divider. Car: wheelbase 2.7 m, turning radius 4 m; trailer 3.5 m x 1.8 m, hitch 3.5 m.
# Two forward quarter turns and back the way it came, one leg up: no cusp.
# Units: metres and degrees.
nhplan: 1
name: u8-one-trailer
angles: deg
bounds: [0, 0, 38, 30]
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
  - polygon: [[0, 0], [38, 0], [38, 2], [0, 2]]          # south wall
  - polygon: [[0, 28], [38, 28], [38, 30], [0, 30]]      # north wall
  - polygon: [[35, 2], [38, 2], [38, 28], [35, 28]]      # east wall
  - polygon: [[0, 10], [27, 10], [27, 20], [0, 20]]      # the divider
queries:
  - name: u-turn
    start: [9, 6, 0]
    goal: [9, 24, 180]
