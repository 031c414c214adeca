# A slalom: walls across a 16 m wide corridor, each leaving a 4 m gap at
# alternate sides. The car (4 m turning radius) must weave through the gaps.
nhplan: 1
name: slalom
angles: deg
bounds: [0, 0, 44, 16]
vehicle: car
obstacles:
  - rectangle: {center: [11, 6.0], size: [0.6, 12.0]}   # gap at the top: y in [12, 16]
  - rectangle: {center: [22, 10.0], size: [0.6, 12.0]}  # gap at the bottom: y in [0, 4]
  - rectangle: {center: [33, 6.0], size: [0.6, 12.0]}   # gap at the top
queries:
  - name: through
    start: [3.0, 8.0, 0]
    goal: [40.0, 8.0, 0]
  - name: back
    start: [40.0, 13.0, 180]
    goal: [6.0, 3.0, 180]
