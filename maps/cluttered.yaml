# A cluttered yard: rotated rectangles (crates, containers) and circles (posts,
# trees) scattered over 40 x 30 m; paths must thread between them.
nhplan: 1
name: cluttered
angles: deg
bounds: [0, 0, 40, 30]
vehicle: car
obstacles:
  - rectangle: {center: [8, 6], size: [4, 2], yaw: 30}
  - rectangle: {center: [15, 12], size: [6, 2.4], yaw: -20}
  - rectangle: {center: [6, 18], size: [3, 3], yaw: 45}
  - rectangle: {center: [22, 5], size: [5, 2.5], yaw: 80}
  - rectangle: {center: [26, 16], size: [7, 2.4], yaw: 10}
  - rectangle: {center: [14, 24], size: [4, 2], yaw: -60}
  - rectangle: {center: [33, 8], size: [3, 3], yaw: 15}
  - rectangle: {center: [33, 23], size: [6, 2.2], yaw: -35}
  - rectangle: {center: [22, 27], size: [3, 1.5], yaw: 0}
  - rectangle: {center: [3, 11], size: [2.5, 1.2], yaw: 70}
  - circle: {center: [12, 3], radius: 1.0}
  - circle: {center: [20, 20], radius: 1.5}
  - circle: {center: [28, 10], radius: 0.8}
  - circle: {center: [8, 27], radius: 1.2}
  - circle: {center: [37, 15], radius: 1.0}
  - circle: {center: [17, 17], radius: 0.6}
  - circle: {center: [29, 3], radius: 0.7}
  - polygon: [[36, 26], [40, 26], [40, 30], [34, 30]]     # a corner building
queries:
  - name: across
    start: [2.5, 2.5, 0]
    goal: [38.0, 18.0, 90]
  - name: return
    start: [36.0, 3.0, 180]
    goal: [3.0, 24.0, 90]
