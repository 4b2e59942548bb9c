"""The HDF5 store: sweep results and design studies written and read back. The work is done in
one module a topic, and every name is named here too (``store.read_summary``, ...):

- ``sweep_format``: the sweep file's format (name, versions, what it holds: ``Layout``), the
  root attributes of a run, the flat rows of the grid as boxes of the file's index space;
- ``checksums``: the CRC-32s of the chunks, the summary and the grid axes;
- ``sweep_writer``: ``SweepWriter``, with the workers' ``RawSink`` and ``Packer``;
- ``sweep_resume``: whether and how a partial file is continued (``--resume``);
- ``sweep_reader``: reading results back, checked; the checks every reader shares;
- ``xdmf``: the ParaView sidecar of a 3-D result;
- ``study_store``: design study files.

Only these modules touch HDF5 (and the workers' ``RawSink``, through plain file writes).
"""

from __future__ import annotations

from .checksums import axes_crc as axes_crc
from .checksums import chained_checksum as chained_checksum
from .checksums import checksum as checksum
from .checksums import checksums as checksums
from .checksums import summary_crc as summary_crc
from .files import partial_path as partial_path
from .study_store import STUDY_FORMAT as STUDY_FORMAT
from .study_store import STUDY_FORMAT_VERSION as STUDY_FORMAT_VERSION
from .study_store import STUDY_UNITS as STUDY_UNITS
from .study_store import read_study as read_study
from .study_store import write_study as write_study
from .sweep_format import AREA_SUFFIXES as AREA_SUFFIXES
from .sweep_format import AXIS_UNITS as AXIS_UNITS
from .sweep_format import BASE_STATS as BASE_STATS
from .sweep_format import CHUNKS as CHUNKS
from .sweep_format import COMPRESSIONS as COMPRESSIONS
from .sweep_format import FORMAT as FORMAT
from .sweep_format import FORMAT_VERSION as FORMAT_VERSION
from .sweep_format import GZIP_LEVEL as GZIP_LEVEL
from .sweep_format import OPTION_ATTRS as OPTION_ATTRS
from .sweep_format import OPTION_SUMMARY_KEYS as OPTION_SUMMARY_KEYS
from .sweep_format import PROGRESS as PROGRESS
from .sweep_format import READS as READS
from .sweep_format import ROW_KEYS as ROW_KEYS
from .sweep_format import SUMMARY_KEYS as SUMMARY_KEYS
from .sweep_format import TOTAL_SUMMARY_KEYS as TOTAL_SUMMARY_KEYS
from .sweep_format import TOTALS as TOTALS
from .sweep_format import Layout as Layout
from .sweep_format import axis_units as axis_units
from .sweep_format import box_shape as box_shape
from .sweep_format import is_summary_key as is_summary_key
from .sweep_format import read_rows as read_rows
from .sweep_format import row_boxes as row_boxes
from .sweep_format import run_attrs as run_attrs
from .sweep_format import text_array as text_array
from .sweep_format import tolerances as tolerances
from .sweep_reader import axis_names as axis_names
from .sweep_reader import open_file as open_file
from .sweep_reader import plain as plain
from .sweep_reader import read_fields as read_fields
from .sweep_reader import read_robot_yaml as read_robot_yaml
from .sweep_reader import read_summary as read_summary
from .sweep_reader import reading as reading
from .sweep_reader import reason as reason
from .sweep_reader import verify_result as verify_result
from .sweep_resume import START_OVER as START_OVER
from .sweep_resume import ResumeState as ResumeState
from .sweep_resume import inspect_partial as inspect_partial
from .sweep_resume import partial_record as partial_record
from .sweep_resume import resume_problem as resume_problem
from .sweep_writer import COMMIT_EVERY as COMMIT_EVERY
from .sweep_writer import Packer as Packer
from .sweep_writer import RawSink as RawSink
from .sweep_writer import SweepWriter as SweepWriter
from .sweep_writer import packs_chunks as packs_chunks
from .xdmf import escape as escape
from .xdmf import quoteattr as quoteattr
from .xdmf import write_xdmf as write_xdmf
from .xdmf import xdmf_path as xdmf_path

__all__ = ["partial_path"]

# the old private names, kept for now
_STUDY_UNITS = STUDY_UNITS
_plain = plain
