"""Results on disk read back as data: sweep and map Parquet files, simulation NPZ files.

:func:`read_sweep` opens what ``pinflex map``, ``sweep`` and ``montecarlo`` write
(one row per task, units in the column metadata), :func:`read_simulation` what
``pinflex simulate`` writes (format ``pinflex-simulation-1``, see
:mod:`pinflex.coupled.simulate`). Both have ``to_pandas()`` (pandas is the optional
``pinflex[pandas]`` extra) and need neither Pinocchio nor the viewer.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pinflex._display import html_table, short_repr
from pinflex.exceptions import ConfigError
from pinflex.fileio import check_input_file

if TYPE_CHECKING:
    import pandas
    import pyarrow

SIMULATION_FORMAT = "pinflex-simulation-1"
"""The ``format`` entry of the simulation files this module reads."""

_SIM_REQUIRED = ("format", "t", "q", "eta", "config_toml")
_SIM_CHANNELS = {  # NPZ entry -> (column stem, unit)
    "platform": ("platform", "m"),
    "sliders": ("slider", "m"),
    "motor_speed": ("motor_speed", "rad/s"),
    "motor_current": ("motor_current", "A"),
    "voltage": ("armature_voltage", "V"),
    "gear_torque": ("gear_torque", "N m"),
}


def _pandas() -> Any:
    try:
        return importlib.import_module("pandas")
    except ImportError as exc:
        raise ImportError("to_pandas needs pandas: pip install 'pinflex[pandas]'") from exc


@dataclass(frozen=True, eq=False)
class SweepFile:
    """A sweep or map result read from its Parquet file.

    Attributes:
        table: the rows (``id``, the task's inputs, then the evaluator's columns).
        path: the file.
        metadata: the file's schema metadata (``pinflex.*`` keys: fingerprint,
            evaluator, sweep description).
        units: column name -> unit, for the columns that declare one.
    """

    table: pyarrow.Table
    path: Path
    metadata: dict[str, str]
    units: dict[str, str]

    def to_pandas(self) -> pandas.DataFrame:
        """The rows as a pandas DataFrame (``units`` in ``DataFrame.attrs``)."""
        _pandas()
        frame = self.table.to_pandas()
        frame.attrs["units"] = dict(self.units)
        return frame

    def __repr__(self) -> str:
        return short_repr("SweepFile", rows=self.table.num_rows,
                          columns=self.table.num_columns, path=str(self.path))

    def _repr_html_(self) -> str:
        head = self.table.slice(0, 10).to_pylist()
        names = self.table.column_names
        header = [f"{n} [{self.units[n]}]" if n in self.units else n for n in names]
        caption = (f"{self.path.name}: {self.table.num_rows} rows"
                   + (" (first 10)" if self.table.num_rows > 10 else ""))
        return html_table(caption, header, [[row[n] for n in names] for row in head])


def read_sweep(path: str | Path) -> SweepFile:
    """Read a ``pinflex map`` / ``sweep`` / ``montecarlo`` Parquet file.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ConfigError: it is not a Parquet file written by pinflex.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"sweep file '{path}' does not exist")
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise ConfigError(f"sweep file '{path}' is not a Parquet file: {exc}") from exc
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    if "pinflex.fingerprint" not in meta:
        raise ConfigError(f"sweep file '{path}' was not written by pinflex (no "
                          "pinflex.fingerprint in its metadata)", key="pinflex.fingerprint")
    return SweepFile(table, path, meta, column_units(table))


def column_units(table: pyarrow.Table) -> dict[str, str]:
    """Column name -> unit, from the ``unit`` entry of each field's metadata."""
    return {f.name: f.metadata[b"unit"].decode() for f in table.schema
            if f.metadata and b"unit" in f.metadata}


@dataclass(frozen=True, eq=False)
class SimulationFile:
    """A ``pinflex simulate`` result read from its NPZ file.

    Attributes:
        path: the file.
        data: every entry of the file (arrays; 0-d arrays for the scalars and strings).
    """

    path: Path
    data: dict[str, np.ndarray]

    @property
    def t(self) -> np.ndarray:
        """Sample times (n,) [s]."""
        return self.data["t"]

    @property
    def config_toml(self) -> str:
        """The robot file the simulation ran with (TOML text)."""
        return str(self.data["config_toml"][()])

    @property
    def method(self) -> str:
        """The integrator, ``bdf`` or ``rk4``."""
        return str(self.data["method"][()]) if "method" in self.data else "bdf"

    @property
    def rk4_unresolved(self) -> str:
        """RK4's treatment of the modes above the output's Nyquist rate: ``keep`` or ``damp``.

        Empty for ``bdf``; ``keep`` for an RK4 file written before the choice existed.
        """
        if "rk4_unresolved" in self.data:
            return str(self.data["rk4_unresolved"][()])
        return "keep" if self.method == "rk4" else ""

    @property
    def flexible_links(self) -> list[str]:
        """The flexible links in the order of ``rod_midspan_deflection``.

        Read from the names of their modal coordinates (``eta.<link>.<coordinate>``) in
        the file's ``coordinate_names``.
        """
        names = [str(n) for n in np.ravel(self.data.get("coordinate_names", np.zeros(0)))]
        return list(dict.fromkeys(n.split(".")[1] for n in names
                                  if n.startswith("eta.") and n.count(".") >= 2))

    def columns(self) -> dict[str, tuple[np.ndarray, str]]:
        """Every signal of the file as one named column: name -> (values (n,), unit)."""
        out: dict[str, tuple[np.ndarray, str]] = {}
        for entry, (stem, unit) in _SIM_CHANNELS.items():
            if entry not in self.data:
                continue
            block = np.asarray(self.data[entry], dtype=float)
            labels = "xyz" if entry == "platform" else range(1, block.shape[1] + 1)
            for k, lab in enumerate(labels):
                out[f"{stem}_{lab}"] = (block[:, k], unit)
        defl = self.data.get("rod_midspan_deflection")
        if defl is not None and defl.size:
            rods = self.flexible_links
            if defl.shape[1] != len(rods):
                raise ConfigError(f"simulation file '{self.path}': rod_midspan_deflection has "
                                  f"{defl.shape[1]} rods, expected {len(rods)}",
                                  key="rod_midspan_deflection")
            for k, rod in enumerate(rods):
                for j, ax in enumerate("yz"):
                    out[f"{rod}.midspan_{ax}"] = (np.asarray(defl[:, k, j], float), "m")
        if "loop_residual" in self.data:
            out["loop_residual"] = (np.asarray(self.data["loop_residual"], float), "m")
        return out

    def to_pandas(self) -> pandas.DataFrame:
        """The signals as a pandas DataFrame indexed by ``t`` [s] (units in ``attrs``)."""
        pd = _pandas()
        cols = self.columns()
        frame = pd.DataFrame({name: values for name, (values, _) in cols.items()},
                             index=pd.Index(self.t, name="t"))
        frame.attrs["units"] = {"t": "s", **{name: unit for name, (_, unit) in cols.items()}}
        return frame

    def __repr__(self) -> str:
        t = self.t
        return short_repr("SimulationFile", method=self.method, samples=t.size,
                          span=f"{t[-1] - t[0]:.6g} s" if t.size else "0 s",
                          path=str(self.path))

    def _repr_html_(self) -> str:
        rows = [[name, unit, float(np.min(v)), float(np.max(v))]
                for name, (v, unit) in self.columns().items()]
        return html_table(f"{self.path.name}: {self.t.size} samples, method {self.method}",
                          ["signal", "unit", "min", "max"], rows)


def read_simulation(path: str | Path) -> SimulationFile:
    """Read a ``pinflex simulate`` NPZ file and check its format.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ConfigError: not a readable NPZ file, another format, or an entry missing.
    """
    path = Path(path)
    check_input_file(path, "simulation file", max_bytes=None)
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except FileNotFoundError:
        raise
    except (OSError, ValueError) as exc:
        raise ConfigError(f"simulation file '{path}' is not a readable NPZ file: {exc}") from exc
    for key in _SIM_REQUIRED:
        if key not in data:
            raise ConfigError(f"simulation file '{path}' lacks the entry '{key}'", key=key)
    fmt = str(data["format"][()])
    if fmt != SIMULATION_FORMAT:
        raise ConfigError(
            f"simulation file '{path}' has format {fmt!r}; pinflex reads {SIMULATION_FORMAT!r}",
            key="format",
        )
    data["t"] = np.asarray(data["t"], dtype=float).reshape(-1)
    return SimulationFile(path, data)


__all__ = [
    "SIMULATION_FORMAT",
    "SimulationFile",
    "SweepFile",
    "column_units",
    "read_simulation",
    "read_sweep",
]
