# A room of the kit's own design: an L-shaped flat, a living room along the
# bottom and a bedroom up the left, with furniture of several materials.
# 60 x 40 cells of 0.2 m (12 m x 8 m); coordinates in cells, origin lower-left.
name: L-shaped flat
seed: 3
grid: {cols: 60, rows: 40, cell: 0.2}
room:
  # the outer walls: the flat's top-right quarter is someone else's
  boundary: [[0, 0], [60, 0], [60, 20], [30, 20], [30, 40], [0, 40]]
  material: smooth
  height: 2.5
  obstacles:
    # a partial wall between the living room and the bedroom, open at both ends
    - {name: bedroom wall, polygon: [[8, 22], [24, 22], [24, 23], [8, 23]]}
    - {name: sofa, rect: {x: 34, y: 8, w: 10, h: 3}, height: 0.9, material: fabric}
    - {name: bookcase, rect: {x: 50, y: 12, w: 6, h: 2}}
    - {name: armchair, rect: {x: 46, y: 4, w: 3, h: 3, angle: 30}, material: fabric}
    - {name: bed, rect: {x: 10, y: 30, w: 8, h: 6}, height: 0.6, material: fabric}
    - {name: wardrobe, rect: {x: 22, y: 34, w: 4, h: 3, angle: 20}}
    - {name: column, circle: {center: [30, 6], radius: 1.5}}
materials:
  fabric: {critical_angle: 60}   # soft furniture scatters the beam
robot:
  step: 1
  safety: 3
  scans:
    - {start: [5, 5], heading: 0}
  stop: null
