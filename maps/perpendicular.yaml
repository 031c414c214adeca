# Back-in perpendicular parking: a row of 2.7 m bays with one free, an aisle
# 6.5 m wide, a row of parked cars opposite. The car must end in the bay facing
# out (backed in), which it can only do with a cusp in the aisle.
nhplan: 1
name: back-in-parking
angles: deg
bounds: [0, 0, 30, 17]
vehicle: car
obstacles:
  # bottom row: bays 2.7 m wide between x = 2 and 28; the free bay is x in [13.1, 15.8]
  - rectangle: {center: [5.0, 2.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [7.7, 2.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [10.4, 2.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [17.9, 2.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [20.6, 2.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [23.3, 2.45], size: [1.8, 4.5], yaw: 0}
  - polygon: [[0, 0], [30, 0], [30, 0.1], [0, 0.1]]      # wall behind the bays
  # top row, parked nose-in
  - rectangle: {center: [6.0, 14.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [11.4, 14.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [14.1, 14.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [19.5, 14.45], size: [1.8, 4.5], yaw: 0}
  - rectangle: {center: [24.9, 14.45], size: [1.8, 4.5], yaw: 0}
queries:
  - name: back-in
    start: [3.0, 8.5, 0]
    goal: [14.45, 1.6, 90]
  - name: drive-out
    start: [14.45, 1.6, 90]
    goal: [25.0, 8.5, 0]
