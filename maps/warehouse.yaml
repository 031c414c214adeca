# Warehouse aisles: five long racks 1.2 m deep with 4.8 m aisles between them,
# a cross aisle at each end. A forklift-sized car moves from one aisle into
# another, facing the other way.
nhplan: 1
name: warehouse
angles: deg
bounds: [0, 0, 40, 32]
vehicle: car
obstacles:
  - rectangle: {center: [20, 3.0], size: [28, 1.2]}
  - rectangle: {center: [20, 9.0], size: [28, 1.2]}
  - rectangle: {center: [20, 15.0], size: [28, 1.2]}
  - rectangle: {center: [20, 21.0], size: [28, 1.2]}
  - rectangle: {center: [20, 27.0], size: [28, 1.2]}
  - circle: {center: [3.0, 30.0], radius: 0.5}             # a pillar
  - circle: {center: [37.0, 0.9], radius: 0.5}
queries:
  - name: aisle-to-aisle
    start: [12.0, 6.0, 0]
    goal: [26.0, 18.0, 180]
  - name: pick
    start: [30.0, 24.0, 180]
    goal: [10.0, 12.0, 0]
