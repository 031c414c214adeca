# A car towing two trailers through an L-shaped corridor (issue 7): 8 m wide, a right-angle
# turn to the north. The trailers cut the corner inside the car's track (off-tracking), so the
# corner must be taken wide. Units: metres and degrees. Vehicle: car-2-trailers (car 4.5 m,
# two 3 m trailers on 3 m hitches, turning radius 4 m).
nhplan: 1
name: l-corridor
angles: deg
bounds: [0, 0, 40, 40]
vehicle: car-2-trailers
obstacles:
  - polygon: [[0, 0], [40, 0], [40, 2], [0, 2]]              # south wall
  - polygon: [[0, 10], [24, 10], [24, 40], [0, 40]]        # the inside of the L
  - polygon: [[32, 2], [40, 2], [40, 40], [32, 40]]          # east wall
queries:
  - name: corner
    start: [12, 6, 0]           # heading east, trailers straight behind
    goal: [28, 30, 90]          # heading north in the vertical leg
