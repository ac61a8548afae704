# What is wrong: the world class names a package that does not exist.
name: Missing world package
world: no_such_package.rooms:MyWorld  # <- problem
grid: {cols: 20, rows: 15, cell: 0.2}
