"""The toolkit's jobs: each writes one result folder (a table, figures, runs and replays).

`reproduce` runs the paper's two scenarios and writes Table 3, the figures and a replay of
every run.

Layer: the top of the library, beside `t3kr.cli` which parses the command line for it:
imports every subpackage below (`t3kr.experiments`, `t3kr.identification`, `t3kr.viewer`, ...);
none of them imports it.
"""

from t3kr.jobs.reproduce import load_gains, reproduce

__all__ = ["load_gains", "reproduce"]
