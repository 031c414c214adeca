# Trailer suite (issue 16): the car-steer preset backs into a 2.8 m perpendicular bay of a car
# park (bays to the north of a 7 m aisle, cars in the neighbouring bays), ending facing south with
# the wheels straight. Units: metres and degrees.
nhplan: 1
name: perpendicular-car-steer
angles: deg
bounds: [0, 0, 30, 20]
vehicle: car-steer
obstacles:
  - polygon: [[0, 0], [30, 0], [30, 2], [0, 2]]                 # the aisle's south side
  - rectangle: {center: [11.6, 11.5], size: [1.8, 4.6], yaw: 0} # parked cars, one bay each side
  - rectangle: {center: [17.2, 11.5], size: [1.8, 4.6], yaw: 0}
  - polygon: [[0, 9], [10.0, 9], [10.0, 20], [0, 20]]           # the rest of the row
  - polygon: [[18.8, 9], [30, 9], [30, 20], [18.8, 20]]
  - polygon: [[10, 14.5], [18.8, 14.5], [18.8, 20], [10, 20]]   # the wall behind the bays
queries:
  - name: park
    start: [4, 5.5, 0, 0]        # heading east along the aisle
    goal: [14.4, 13.0, -90, 0]   # in the middle bay, facing south (the aisle)
