"""Test campaigns: many recordings into one results store, a query and an overview.

- :func:`~groanlab.campaign.inputs.find_recordings`: folder, glob, file, list file;
- :func:`~groanlab.campaign.run.run_campaign`: analyse (and validate) what changed,
  write ``recordings.parquet`` and ``episodes.parquet`` (:mod:`groanlab.campaign.store`,
  schema in docs/campaign.md) with the conditions of :mod:`groanlab.campaign.conditions`;
- :func:`~groanlab.campaign.query.query`: DuckDB SQL over the store;
- :func:`~groanlab.campaign.overview.write_overview`: the HTML overview, figures, CSV.
"""

from __future__ import annotations

from groanlab.campaign.conditions import compile_pattern, side_table
from groanlab.campaign.inputs import find_recordings
from groanlab.campaign.query import query
from groanlab.campaign.run import CampaignResult, run_campaign
from groanlab.campaign.store import SCHEMA_VERSION, read_store

__all__ = ["SCHEMA_VERSION", "CampaignResult", "compile_pattern", "find_recordings", "query",
           "read_store", "run_campaign", "side_table"]
