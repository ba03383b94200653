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
