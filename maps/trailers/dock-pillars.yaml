# Trailer suite (issue 16): a car with a box trailer backs into a narrow garage bay (3.4 m wide,
# 7 m deep) in a building on the south side; pillars of a car port stand in front of the
# neighbouring bays and a van is parked close by. The car arrives heading west and ends facing
# north with the trailer in the bay. Car: wheelbase 2.7 m, turning radius 4 m; trailer 3.5 m x
# 1.8 m, hitch 3.5 m. Units: metres and degrees.
nhplan: 1
name: dock-pillars
angles: deg
bounds: [0, 0, 40, 30]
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
  - polygon: [[0, 0], [18.3, 0], [18.3, 7], [0, 7]]          # the building, west of the bay
  - polygon: [[21.7, 0], [40, 0], [40, 7], [21.7, 7]]        # and east of it
  - circle: {center: [15.5, 9.0], radius: 0.3}               # car-port pillars
  - circle: {center: [24.5, 9.0], radius: 0.3}
  - rectangle: {center: [30, 10.5], size: [5.0, 2.0], yaw: 90} # a parked van
  - polygon: [[0, 27], [40, 27], [40, 30], [0, 30]]          # the far side of the lane
queries:
  - name: dock
    start: [34, 20, 180]
    goal: [20, 8.5, 90]
