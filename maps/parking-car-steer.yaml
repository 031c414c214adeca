# The parallel-parking street of parking.yaml for the car whose steering angle is a state
# (car-steer: continuous curvature, the steering angle starts and ends straight). Issue 7.
# Units: metres and degrees.
nhplan: 1
name: parallel-parking-car-steer
angles: deg
bounds: [0, 0, 32, 12]
vehicle: car-steer
obstacles:
  - polygon: [[0, 0], [32, 0], [32, 1], [0, 1]]                  # curb / pavement
  - rectangle: {center: [4.0, 2.1], size: [4.5, 1.8], yaw: 0}    # parked cars
  - rectangle: {center: [9.2, 2.1], size: [4.5, 1.8], yaw: 0}
  #   the free slot is x in [11.45, 17.75]: 6.3 m
  - rectangle: {center: [20.0, 2.1], size: [4.5, 1.8], yaw: 0}
  - rectangle: {center: [25.2, 2.1], size: [4.5, 1.8], yaw: 0}
  - polygon: [[0, 10.5], [32, 10.5], [32, 12], [0, 12]]          # buildings across the street
queries:
  - name: park
    start: [3.0, 6.0, 0, 0]
    goal: [13.5, 2.1, 0, 0]
