"""lqdg_log: recorded LCM logs of lqdg flights, read into pandas (docs/telemetry.md).

read_log(path) gives a Log whose flights each hold one DataFrame per channel, with the SIL
CSV's column names; the command `lqdg-log` (lqdg_log.cli) prints summaries and writes CSV and
MCAP files from them.
"""
from .reader import (CONTROLLERS, STATES, Flight, Log, LogError, csv_columns, load_types,
                     read_log)

__all__ = ["CONTROLLERS", "STATES", "Flight", "Log", "LogError", "csv_columns", "load_types",
           "read_log"]
