"""Studies: many variants of one config on Dask (study, studyrun), combined into one dataset
with its metrics (studyresult) and, across resolutions, observed order and GCI (convergence)."""
