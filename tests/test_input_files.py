"""The model file is read only if it is a regular file: a FIFO would block the read for
good and a device never end (issue 19, item 6)."""

import os

import pytest

import machdyn
import machdyn.cli
from machdyn.model.loader import ModelFileError


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
def test_a_fifo_as_the_model_file_is_refused_without_opening_it(tmp_path):
    fifo = tmp_path / "model.yaml"
    os.mkfifo(fifo)
    with pytest.raises(ModelFileError, match="is a FIFO .named pipe., not a regular file"):
        machdyn.load(fifo)


def test_a_device_as_the_model_file_is_refused(capsys):
    assert machdyn.cli.main(["check", "/dev/zero"]) == 2
    assert "/dev/zero: cannot read the model file: is a character device" in \
        capsys.readouterr().err


def test_a_joint_to_the_ground_may_name_the_moving_beam_first():
    """Springs written `bodies: [bar, ground]` on a beam that an axis moves: their points
    move with the ground (docs/model-format.md: with body b), so the bar slides over them.
    At X = 0.05 m that is the bar with springs `[ground, bar]` 0.05 m further back along
    it (before: KeyError 'ground' in prepare)."""
    from helpers import beam, slender_section

    from machdyn.joints.linear import LinearLaw

    def model(sides, at):
        bar = beam("bar", 1.0, 8, slender_section(0.05, 0.03))
        springs = tuple(machdyn.SpringJoint(f"s{i}", *sides, (x, 0, 0), LinearLaw((1e7,) * 6))
                        for i, x in enumerate(at))
        return machdyn.Model((bar,), springs, (machdyn.Axis("X", (1, 0, 0), -0.1, 0.1,
                                                            ("bar",)),))

    over = machdyn.modes_at(model(("bar", "ground"), (0.2, 0.8)), {"X": 0.05}, n=4)
    along = machdyn.modes_at(model(("ground", "bar"), (0.15, 0.75)), {"X": 0.05}, n=4)
    assert over.frequency_hz == pytest.approx(along.frequency_hz, rel=1e-10)
