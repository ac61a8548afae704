# What is wrong: the file holds comments only, no scenario.
