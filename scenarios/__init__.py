"""The scenario and sweep files shipped with armcosim (package data: *.toml), found by name:
`armcosim run paper` runs paper.toml from here, wherever the command is started."""
