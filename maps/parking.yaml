# Parallel parking: a street with cars parked along the curb and one free slot
# 6.3 m long, 1.4 lengths of the default car (4.5 m). The car comes down the
# street and must reverse into the slot: a manoeuvre with several cusps.
# Units: metres and degrees.
nhplan: 1
name: parallel-parking
angles: deg
bounds: [0, 0, 32, 12]
vehicle: car
obstacles:
  - polygon: [[0, 0], [32, 0], [32, 1], [0, 1]]                  # curb / pavement
  - rectangle: {center: [4.0, 2.1], size: [4.5, 1.8], yaw: 0}    # parked cars
  - rectangle: {center: [9.2, 2.1], size: [4.5, 1.8], yaw: 0}
  #   the free slot is x in [11.45, 17.75]: 6.3 m
  - rectangle: {center: [20.0, 2.1], size: [4.5, 1.8], yaw: 0}
  - rectangle: {center: [25.2, 2.1], size: [4.5, 1.8], yaw: 0}
  - polygon: [[0, 10.5], [32, 10.5], [32, 12], [0, 12]]          # buildings across the street
  - circle: {center: [29.5, 9.5], radius: 0.6}                   # a tree
queries:
  - name: park
    start: [3.0, 6.0, 0]
    goal: [13.5, 2.1, 0]
  - name: leave
    start: [13.5, 2.1, 0]
    goal: [28.0, 6.5, 0]
