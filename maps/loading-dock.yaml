# A truck with one trailer backs into a loading dock (issue 7). The yard is open to the south;
# the building along the north side has one free bay, 5 m wide and 8 m deep, between two
# trailers already docked. The truck arrives heading east and must back the trailer in.
# Units: metres and degrees. Vehicle: the truck-trailer preset (truck 5.5 m, hitch 5 m,
# trailer 6 m x 2.4 m, turning radius 6 m).
nhplan: 1
name: loading-dock
angles: deg
bounds: [0, 0, 60, 45]
vehicle: truck-trailer
obstacles:
  - polygon: [[0, 36], [27.5, 36], [27.5, 45], [0, 45]]        # the building, west of the bay
  - polygon: [[32.5, 36], [60, 36], [60, 45], [32.5, 45]]      # and east of it
  - polygon: [[27.5, 44], [32.5, 44], [32.5, 45], [27.5, 45]]  # the bay's back wall
  - rectangle: {center: [24.5, 31.5], size: [2.4, 9.0], yaw: 0}   # trailers docked on both sides
  - rectangle: {center: [35.5, 31.5], size: [2.4, 9.0], yaw: 0}
  - circle: {center: [50, 8], radius: 1.5}                        # a light pole in the yard
queries:
  - name: dock
    start: [10, 12, 0]           # heading east, trailer straight behind
    goal: [30, 32, -90]          # facing south: the trailer is in the bay, its rear to the wall
