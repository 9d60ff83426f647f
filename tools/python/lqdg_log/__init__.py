"""lqdg_log: recorded LCM logs of lqdg flights, read into pandas (docs/telemetry.md).

read_log(path) gives a Log whose flights each hold one DataFrame per channel, with the SIL
CSV's column names; the command `lqdg-log` (lqdg_log.cli) prints summaries and writes CSV and
MCAP files from them. The names below are loaded on first use, so that `lqdg-log record`
(which only starts the C++ recorder) does not wait for pandas to import.
"""
__all__ = ["CONTROLLERS", "STATES", "Flight", "Log", "LogError", "csv_columns", "load_types",
           "read_log"]


def __getattr__(name):
    if name in __all__:
        from . import reader
        return getattr(reader, name)
    raise AttributeError(f"module 'lqdg_log' has no attribute {name!r}")
