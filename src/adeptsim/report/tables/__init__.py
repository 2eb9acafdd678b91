"""The thesis's tables rebuilt from artefacts: the project's value, the thesis's value and the
deviation in every cell, and a verdict per table.

Thesis values come from :mod:`adeptsim.reference` (one reference file) and are used only
here, to compare.  Every builder takes the artefact :class:`~.index.Index` and returns a
:class:`Table`; a table whose artefacts are missing says so in its verdict.

One module per table family: :mod:`.modal` (chapter 2), :mod:`.trajectory` (chapter 3),
:mod:`.simulation` (chapter 4), built from the cells, blocks and checks of :mod:`.base`.
:data:`ALL_TABLES` lists every builder in the report's order.
"""

from __future__ import annotations

from .modal import table_2_3, table_2_5, table_2_6
from .simulation import CH4
from .trajectory import table_3_1, table_3_4, table_3_5

__all__ = ["ALL_TABLES", "CH2_CH3", "CH4"]

CH2_CH3 = [table_2_3, table_2_5, table_2_6, table_3_1, table_3_4, table_3_5]
ALL_TABLES = CH2_CH3 + CH4
