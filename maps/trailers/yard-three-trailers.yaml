# Trailer suite (issue 16): the tractor with three trailers of l8-three-trailers.yaml crosses a
# 50 m x 50 m yard with scattered obstacles (containers, bins, poles) from its west side heading
# east to its north-east heading north: forward driving among obstacles.
# Units: metres and degrees.
nhplan: 1
name: yard-three-trailers
angles: deg
bounds: [0, 0, 50, 50]
vehicle:
  name: tractor-3-trailers
  model: trailers
  wheelbase: 2.5
  min_turning_radius: 4.0
  length: 3.5
  width: 1.6
  rear_overhang: 0.6
  trailers:
    - {hitch: 2.5, length: 2.5, width: 1.5, rear_overhang: 0.6}
    - {hitch: 2.5, length: 2.5, width: 1.5, rear_overhang: 0.6}
    - {hitch: 2.5, length: 2.5, width: 1.5, rear_overhang: 0.6}
obstacles:
  - rectangle: {center: [20, 12], size: [6.1, 2.5], yaw: 0}     # containers
  - rectangle: {center: [22, 30], size: [12.2, 2.5], yaw: 90}
  - rectangle: {center: [36, 20], size: [6.1, 2.5], yaw: 30}
  - rectangle: {center: [10, 38], size: [6.1, 2.5], yaw: -20}
  - circle: {center: [30, 6], radius: 1.2}                       # bins and poles
  - circle: {center: [33, 34], radius: 1.0}
  - circle: {center: [44, 10], radius: 0.8}
  - circle: {center: [12, 24], radius: 1.5}
queries:
  - name: across
    start: [12, 6, 0]
    goal: [42, 42, 90]
