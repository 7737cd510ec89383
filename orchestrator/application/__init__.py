"""The application between the faces (the command line, the Python API) and the co-simulation engine
(armcosim.master): a user's options made into a checked run (its scenario file read with what the
engine is told of armcosim's FMUs: scenario_files), the run carried out, its output folder and run
record written; and what every command's process needs around a run: output folders and their
locks, run records, the API's child process, the session's temporary folder, progress, process exit.
"""
