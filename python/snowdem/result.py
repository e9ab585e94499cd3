"""CompressionResult: the record of one compression test."""
from dataclasses import dataclass, field

import numpy as np

from .analysis import classify_regime, stress_drops, threshold_density, yield_strength

SERIES = ("strain", "time", "physical_time", "stress_top", "stress_bottom", "stress_top_current", "density",
          "bonds_intact", "bonds_broken", "bonds_formed", "bonds_healed", "kinetic_energy", "stored_energy",
          "dissipated_energy", "wall_work", "inertial_number")


@dataclass
class CompressionResult:
    """Time series at the recorded strains (SI units, stresses in Pa, compression positive),
    derived numbers and every setting used. ``series`` maps names in SERIES to arrays."""
    series: dict
    settings: dict
    peak_stress: float = float("nan")       # largest instantaneous top stress at any step (Pa)
    peak_strain: float = float("nan")
    snapshots: list = field(default_factory=list)
    # seconds of computing; a run resumed from a checkpoint adds its earlier segments (each to
    # its last checkpoint)
    wall_time: float = 0.0
    completed: bool = True

    def __getattr__(self, name):
        series = self.__dict__.get("series")
        if series is not None and name in series:
            return series[name]
        raise AttributeError(name)

    @property
    def yield_strength(self):
        """Maximum of the top-plate stress curve (Pa): the stresses are averaged over each
        record interval, as a load cell reads them (peak_stress holds the instantaneous peak)."""
        return yield_strength(self.series["stress_top"])

    @property
    def yield_strain(self):
        s = np.asarray(self.series["stress_top"])
        return float(np.asarray(self.series["strain"])[int(np.argmax(s))]) if s.size else float("nan")

    @property
    def regime(self):
        return classify_regime(self.series["strain"], self.series["stress_top"])

    @property
    def stress_drops(self):
        return stress_drops(self.series["strain"], self.series["stress_top"])

    @property
    def threshold_density(self):
        if self.settings.get("mode") != "confined":
            return float("nan")
        return threshold_density(self.series["strain"], self.series["stress_top"], self.settings["initial_density"])

    def summary(self):
        return {"yield_strength": self.yield_strength, "yield_strain": self.yield_strain, "regime": self.regime,
                "threshold_density": self.threshold_density, "wall_time": self.wall_time,
                "strain_rate": self.settings["strain_rate"], "temperature_c": self.settings["temperature_c"],
                "mode": self.settings["mode"], "time_scale": self.settings["time_scaling"]["time_scale"]}

    def to_dataframe(self):
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v) for k, v in self.series.items()})

    def plot(self, ax=None, **kw):
        from .plot import plot_stress_strain

        return plot_stress_strain([self], ax=ax, **kw)
