"""A yt frontend for jaxspmhd snapshots, registered through yt's ``yt.frontends`` entry
point (pyproject.toml), so ``yt.load(snapshot)`` needs no import of jaxspmhd.

Snapshots follow SWIFT's layout and carry ``Header/Code = b"SWIFT"``, which is how yt
recognises that layout; this subclass of yt's SWIFT dataset is the more specialised
match for files whose ``Header/Generator`` names jaxspmhd, and it differs in two ways:
header values stored as length-1 arrays (as SWIFT stores them, and as swiftsimio
requires) are read as scalars (yt 4.4's SWIFT reader converts them with ``int()``,
which numpy 2.4 refuses for arrays), and the domain starts at ``Header/BoxLower`` with
the periodicity of ``Header/Periodic`` instead of at the origin of an all-periodic box.
See docs/formats.md.
"""

from __future__ import annotations

import h5py
import numpy as np
from yt.frontends.swift.data_structures import SwiftDataset


def _scalar(value):
    if isinstance(value, np.ndarray) and value.size == 1:
        return value.reshape(-1)[0]
    return value


class JaxspmhdDataset(SwiftDataset):
    """A jaxspmhd snapshot in yt (fields and units as for SWIFT snapshots)."""

    def _get_info_attributes(self, dataset):
        attrs = super()._get_info_attributes(dataset)
        if dataset == "Header":
            return {k: (v if k == "BoxSize" else _scalar(v)) for k, v in attrs.items()}
        return {k: _scalar(v) for k, v in attrs.items()}

    def _parse_parameter_file(self):
        super()._parse_parameter_file()
        header = self.parameters["header"]
        lower = np.asarray(header.get("BoxLower", np.zeros(3)), dtype=np.float64)
        size = np.asarray(header["BoxSize"], dtype=np.float64)
        self.domain_left_edge = lower
        self.domain_right_edge = lower + size
        if "Periodic" in header:
            self._periodicity = tuple(bool(p) for p in np.ravel(header["Periodic"]))

    @classmethod
    def _is_valid(cls, filename: str, *args, **kwargs) -> bool:
        try:
            with h5py.File(filename, mode="r") as handle:
                generator = handle["Header"].attrs.get("Generator", b"")
        except (OSError, KeyError):
            return False
        if isinstance(generator, bytes):
            generator = generator.decode("utf-8", "replace")
        return str(generator).startswith("jaxspmhd")
