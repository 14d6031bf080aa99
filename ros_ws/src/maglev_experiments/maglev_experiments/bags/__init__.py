"""Bags: typestore, crash-safe rosbag2/MCAP recording core, experiment metadata, repair, bulk reading."""

from .accounting import CountCheck, TopicAccount, check_counts
from .bulk import BagTopic, McapBag, TopicArrays, read_topic_arrays, read_topic_arrays_slow
from .cdr_layout import CdrLayout, compile_layout
from .errors import (
    BagError,
    BagFormatError,
    LayoutError,
    MetadataError,
    RecorderStateError,
    TopicSelectionError,
    UnknownTypeError,
)
from .from_arrays import write_arrays_bag
from .info import bag_info
from .metadata import BagMetadata, ExperimentMetadata, SweepStep, parse_custom_data
from .recorder import BagRecorder, RecordingReport
from .repair import RepairReport, repair_bag
from .typestore import maglev_typestore
from .writer import BagWriter, WriterOptions

__all__ = [
    "BagError",
    "BagFormatError",
    "BagMetadata",
    "BagRecorder",
    "BagTopic",
    "BagWriter",
    "CdrLayout",
    "CountCheck",
    "ExperimentMetadata",
    "LayoutError",
    "McapBag",
    "MetadataError",
    "RecorderStateError",
    "RecordingReport",
    "RepairReport",
    "SweepStep",
    "TopicAccount",
    "TopicArrays",
    "TopicSelectionError",
    "UnknownTypeError",
    "WriterOptions",
    "bag_info",
    "check_counts",
    "compile_layout",
    "maglev_typestore",
    "parse_custom_data",
    "read_topic_arrays",
    "read_topic_arrays_slow",
    "repair_bag",
    "write_arrays_bag",
]
