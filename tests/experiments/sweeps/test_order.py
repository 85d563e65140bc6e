"""The order a sweep runs its points in: whole blocks (replicas) first."""

from __future__ import annotations

from experiments.sweeps.execution import block_order
from experiments.sweeps.file import load_sweep


def test_points_run_replica_by_replica(tmp_path, tiny_scene):
    # 3 values x 2 replicas declared replicas-fastest; run order: every value of replica 0,
    # then of replica 1, each in declaration order, and no point lost or repeated
    (tmp_path / "base.toml").write_bytes(tiny_scene.read_bytes())
    path = tmp_path / "s.toml"
    path.write_text(
        'name = "s"\nbase = "base.toml"\nreplicas = 2\n[axes]\ngamma = [0.6, 0.65, 0.7]\n'
    )
    points = load_sweep(path).points
    assert [p.replica for p in points] == [0, 1, 0, 1, 0, 1]
    order = block_order(points)
    assert [(p.replica, p.params["disks.packing_fraction"]) for p in order] == [
        (r, g) for r in (0, 1) for g in (0.6, 0.65, 0.7)
    ]
