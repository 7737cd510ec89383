"""The paper's study on top of the master: tracking metrics, Table 1, figures and the report."""
