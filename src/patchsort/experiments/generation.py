"""One generation of ``patchsort evolve`` as an experiment: every genome on every seed.

Apart from ``experiments.evolve`` so that the store can read a generation's manifest
(``Store.spec``, which ``verify`` uses) without importing the runner that imports the store.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from patchsort.experiments.grid import ExperimentSpec, Task


@dataclass(frozen=True)
class GenerationSpec(ExperimentSpec):
    """One generation's trials as an experiment: every genome on every training seed.

    The genomes go into each task's config (``controller.evolved.weights``), so a trial
    file repeats its trial on its own; task keys name the generation, the genome's index
    and the seed (``g0003_c07_s1``), not the weights.
    """

    generation: int = 0
    genomes: tuple[tuple[float, ...], ...] = field(default=())

    def tasks(self) -> list[Task]:
        base, out = self.base, []
        for k, genome in enumerate(self.genomes):
            cell = base.with_overrides({"controller.evolved.weights": list(genome)})
            params = (("controller", cell.controller.name), ("robots", cell.robots.count),
                      ("genome", k))
            for i in range(self.trials):
                seed = self.seed_base + i
                config = cell.with_overrides({"experiment.seed": seed})
                out.append(Task(key=f"g{self.generation:04d}_c{k:03d}_s{seed}", params=params,
                                seed=seed, config_toml=config.to_toml()))
        return out

    def manifest(self) -> dict[str, Any]:
        data = super().manifest()
        data["evolve"] = {"generation": self.generation,
                          "genomes": [list(g) for g in self.genomes]}
        return data

    @classmethod
    def from_manifest(cls, data: dict[str, Any]) -> GenerationSpec:
        """The generation a store's manifest describes (``Store.spec``: verify reads it)."""
        spec = ExperimentSpec.from_manifest(data)
        gen = data["evolve"]
        return cls(base_toml=spec.base_toml, axes=spec.axes, trials=spec.trials,
                   seed_base=spec.seed_base, generation=int(gen["generation"]),
                   genomes=tuple(tuple(float(v) for v in g) for g in gen["genomes"]))
