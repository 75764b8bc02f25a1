"""The presentation layer: plots, text tables, the Meshcat viewer and replays, the reports the
command line writes, and the command line itself. Uses every layer below."""
