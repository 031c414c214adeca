# Trailer suite (issue 16): the truck of the truck-trailer preset drives north along the yard and
# backs its trailer west-to-east into a bay in a building on the east side, between two trailers
# already docked that stick out 8.5 m. A side approach: a driver pulls past the bay and backs in
# with one or two cusps. Truck 5.5 m, hitch 5 m, trailer 6 m x 2.4 m, turning radius 6 m.
# Units: metres and degrees.
nhplan: 1
name: dock-side
angles: deg
bounds: [0, 0, 50, 44]
vehicle: truck-trailer
obstacles:
  - polygon: [[42, 0], [50, 0], [50, 17.5], [42, 17.5]]        # the building, south of the bay
  - polygon: [[42, 22.5], [50, 22.5], [50, 44], [42, 44]]      # and north of it
  - polygon: [[49, 17.5], [50, 17.5], [50, 22.5], [49, 22.5]]  # the bay's back wall
  - rectangle: {center: [37.75, 15.0], size: [8.5, 2.4], yaw: 0}   # docked trailers
  - rectangle: {center: [37.75, 25.0], size: [8.5, 2.4], yaw: 0}
queries:
  - name: dock
    start: [14, 14, 90]         # heading north, trailer straight behind
    goal: [42, 20, 180]          # facing west: the trailer in the bay, its rear to the wall
