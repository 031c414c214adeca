# Trailer suite (issue 16): the car-steer preset (steering angle as a state: continuous
# curvature) parks in a 6.8 m slot on the north kerb of a street while driving west. The car's
# Reeds-Shepp park needs 2 cusps; a driver with a real steering wheel 2 or 3.
# Units: metres and degrees.
nhplan: 1
name: parallel-car-steer
angles: deg
bounds: [0, 0, 34, 12]
vehicle: car-steer
obstacles:
  - polygon: [[0, 11], [34, 11], [34, 12], [0, 12]]             # kerb / pavement (north)
  - rectangle: {center: [5.0, 9.9], size: [4.6, 1.8], yaw: 0}   # parked cars
  - rectangle: {center: [10.4, 9.9], size: [4.6, 1.8], yaw: 0}
  #   the free slot is x in [12.7, 19.5]: 6.8 m
  - rectangle: {center: [21.8, 9.9], size: [4.6, 1.8], yaw: 0}
  - rectangle: {center: [27.2, 9.9], size: [4.6, 1.8], yaw: 0}
  - polygon: [[0, 0], [34, 0], [34, 1.5], [0, 1.5]]             # the other side of the street
queries:
  - name: park
    start: [30, 5.5, 180, 0]     # heading west, wheels straight
    goal: [17.8, 9.9, 180, 0]    # in the slot facing west, wheels straight
