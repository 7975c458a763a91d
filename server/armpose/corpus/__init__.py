"""Corpus processing: many sequences, each solved and decoded, written as Parquet.

- :mod:`armpose.corpus.sources`: which sequences a list of paths holds, and loading one;
- :mod:`armpose.corpus.table`: one sequence's solution and decoded path as an Arrow table;
- :mod:`armpose.corpus.run`: the run on Dask (``dask.distributed``), resumable, with progress.

The library call behind ``armpose corpus`` is :func:`run_corpus`; docs/CORPUS.md describes
the output columns.
"""

from armpose.corpus.run import CorpusReport, run_corpus, solve_source
from armpose.corpus.sources import Sequence, SequenceSource, discover, load_sequence
from armpose.corpus.table import SCHEMA, sequence_table

__all__ = ["SCHEMA", "CorpusReport", "Sequence", "SequenceSource", "discover", "load_sequence", "run_corpus",
           "sequence_table", "solve_source"]
