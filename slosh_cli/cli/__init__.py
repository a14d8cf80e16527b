"""The command line: thin click commands that parse, load, call the core, save and print."""
