# Trailer suite (issue 16): the truck-trailer preset in a 60 m x 45 m yard with scattered
# containers parks its trailer backwards between two containers (a 4.5 m gap, open to the east):
# a reversing goal among obstacles. Truck 5.5 m, hitch 5 m, trailer 6 m x 2.4 m, turning radius
# 6 m. Units: metres and degrees.
nhplan: 1
name: yard-reverse
angles: deg
bounds: [0, 0, 60, 45]
vehicle: truck-trailer
obstacles:
  - rectangle: {center: [12, 31.75], size: [12.2, 2.5], yaw: 0}  # the two containers of the slot
  - rectangle: {center: [12, 24.25], size: [12.2, 2.5], yaw: 0}
  - rectangle: {center: [30, 12], size: [6.1, 2.5], yaw: 90}     # containers elsewhere
  - rectangle: {center: [44, 32], size: [12.2, 2.5], yaw: 45}
  - circle: {center: [40, 8], radius: 1.0}
  - polygon: [[0, 20], [4, 20], [4, 36], [0, 36]]                # a wall closing the slot
queries:
  - name: park
    start: [50, 4, 180]          # heading west along the south of the yard
    goal: [18, 28, 0]            # facing east, the trailer between the containers
