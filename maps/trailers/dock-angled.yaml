# Trailer suite (issue 16): a saw-tooth dock: the bay runs into the building (north side) at 60
# degrees to its face, 5.5 m wide, its back wall 8.5 m in. The truck-trailer preset arrives
# heading east and backs the trailer in, ending facing out along the bay (240 degrees).
# A light pole stands in the yard. Units: metres and degrees.
nhplan: 1
name: dock-angled
angles: deg
bounds: [0, 0, 60, 48]
vehicle: truck-trailer
obstacles:
  - polygon: [[0, 36], [26.824, 36], [33.753, 48], [0, 48]]      # the building, west of the bay
  - polygon: [[33.176, 36], [60, 36], [60, 48], [40.104, 48]]    # and east of it
  - polygon: [[31.868, 44.736], [36.632, 41.986], [37.382, 43.285], [32.618, 46.035]]  # back wall
  - circle: {center: [45, 14], radius: 1.0}                      # light pole
queries:
  - name: dock
    start: [8, 16, 0]
    goal: [31.0, 37.732, 240]
