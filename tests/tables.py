"""Rows for a warehouse table in tests: every column of its schema filled by type."""
from __future__ import annotations

import numpy as np
import pyarrow as pa

from schemas import base as schemas


def filled_rows(table: str, n: int, date: str, **values) -> pa.Table:
    """``n`` rows of ``table`` for ``date``, conformed to its schema: timestamps at ``date`` 06:00,
    floats 0.5, 1.5, …, integers 0, 1, …, booleans true, dates ``date``, lists [1, 2], strings ``date``
    for the ``date`` column and "L99" otherwise; ``values`` gives columns outright."""
    spec = schemas.get(table)
    cols = {}
    for f in spec.schema:
        t = f.type
        if f.name in values:
            cols[f.name] = pa.array(values[f.name]).cast(t)
        elif pa.types.is_timestamp(t):
            cols[f.name] = pa.array(np.full(n, np.datetime64(f"{date}T06:00:00", "ns")), pa.timestamp("ns")).cast(t)
        elif pa.types.is_floating(t):
            cols[f.name] = pa.array(np.arange(n) + 0.5, t)
        elif pa.types.is_integer(t):
            cols[f.name] = pa.array(np.arange(n), t)
        elif pa.types.is_boolean(t):
            cols[f.name] = pa.array([True] * n, t)
        elif pa.types.is_date(t):
            cols[f.name] = pa.array([np.datetime64(date, "D")] * n).cast(t)
        elif pa.types.is_list(t):
            cols[f.name] = pa.array([[1, 2]] * n, t)
        else:
            cols[f.name] = pa.array([date if f.name == "date" else "L99"] * n, t)
    return spec.conform(pa.table(cols))
