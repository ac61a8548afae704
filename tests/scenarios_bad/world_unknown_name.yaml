# What is wrong: "polygn" is not a registered world (did you mean "polygon"?).
name: Unknown world
world: polygn  # <- problem
grid: {cols: 20, rows: 15, cell: 0.2}
