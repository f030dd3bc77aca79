"""The paper's reported numbers (Tables I-III, Fig. 10), as data for the report.

Each success rate is over 100 trials (paper §V: "For all experiments, N_total is 100").
"""

SHAPES = ('object1', 'object2', 'object3', 'object4', 'object5', 'object6', 'object7')
PAPER_TRIALS = 100

# Table I: accuracy of the first experiment by number of CAP samples N.
TABLE1 = {
    3: (0.58, 0.52, 0.49, 0.55, 0.44, 0.55, 0.56),
    10: (0.79, 0.86, 0.81, 0.86, 0.92, 0.92, 0.86),
    50: (0.97, 0.98, 0.98, 0.98, 0.98, 0.98, 0.94),
    100: (0.96, 0.98, 0.98, 1.0, 0.98, 0.99, 0.96),
    200: (0.96, 0.97, 1.0, 0.95, 0.97, 0.99, 0.98),
    300: (0.91, 0.99, 0.99, 0.99, 0.99, 1.0, 0.98),
    400: (0.96, 0.99, 0.99, 0.98, 0.99, 0.99, 0.97),
    500: (0.97, 0.97, 0.99, 0.97, 0.98, 1.0, 0.97),
}

# Tables II (pure rotation) and III (pure translation), by configuration.
TABLE2 = {
    'known_pcom': (0.99, 1.0, 0.98, 0.98, 1.0, 0.99, 0.98),
    'proposed': (0.98, 0.99, 1.0, 0.97, 0.96, 1.0, 0.98),
    'pcom_is_vcom': (1.0, 0.97, 1.0, 0.94, 0.99, 0.98, 0.95),
    'no_fde': (0.23, 0.12, 0.15, 0.24, 0.16, 0.21, 0.22),
}
TABLE3 = {
    'known_pcom': (0.92, 0.97, 1.0, 0.97, 0.97, 0.99, 0.98),
    'proposed': (0.98, 0.98, 0.99, 0.97, 0.98, 1.0, 0.99),
    'pcom_is_vcom': (0.98, 0.99, 1.0, 0.95, 0.97, 1.0, 1.0),
    'no_fde': (0.49, 0.70, 0.66, 0.54, 0.56, 0.69, 0.48),
}

# Fig. 10: mean FDE error on the dataset's test data.
FIG10 = {'pcom': {'position_mm': 6.29, 'orientation_deg': 3.03},
         'vcom': {'position_mm': 6.30, 'orientation_deg': 3.77}}


def paper_rate(table, experiment_key, shape):
    """The paper's success rate for a row key (N for Table I, configuration otherwise) and shape, or None."""
    rows = {'table1': TABLE1, 'table2': TABLE2, 'table3': TABLE3}.get(table, {})
    if experiment_key not in rows or shape not in SHAPES:
        return None
    return rows[experiment_key][SHAPES.index(shape)]
