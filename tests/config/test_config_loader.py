"""The shared config reader and error formatter (weaver_sandbox.config.loader / .errors): strict YAML,
one bounded line per bad file, the caller's own error class, pydantic errors worded for the author."""

import pytest
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from weaver_sandbox.config.errors import format_validation_error, validation_problems
from weaver_sandbox.config.loader import ConfigError, load_yaml_text, read_yaml_mapping


class OtherError(ValueError):
    """A caller's own error class (the sweep's, say), built from (file, problems)."""

    def __init__(self, file, problems):
        super().__init__(str(ConfigError(file, problems)))


class Bus(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    baud_rate: int = Field(1_000_000, gt=0)
    port: str = "/dev/ttyUSB0"


def test_duplicate_keys_are_rejected_with_their_line():
    with pytest.raises(yaml.YAMLError, match="duplicate key 'a'"):
        load_yaml_text("a: 1\nb: 2\na: 3\n")
    assert load_yaml_text("a: {b: [1, 2.5, null]}") == {"a": {"b": [1, 2.5, None]}}


@pytest.mark.parametrize(("text", "key", "problem"), [
    ("a: 1\na: 2\n", "line 2, column 1", "duplicate key 'a'"),
    ("- 1\n- 2\n", "", "top level must be a mapping of bus settings (got a list of 2)"),
    ("", "", "file is empty"),
    ("a: [1\n", "line 2, column 1", "YAML syntax error"),
])
def test_read_yaml_mapping_fails_in_one_line_naming_file_and_place(tmp_path, text, key, problem):
    path = tmp_path / "bus.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        read_yaml_mapping(path, what="bus settings")
    assert info.value.file == str(path) and info.value.key == key and problem in info.value.problem
    assert "\n" not in str(info.value)


def test_read_yaml_mapping_takes_the_callers_error_class_and_empty_files(tmp_path):
    with pytest.raises(OtherError, match="nowhere.yaml: no such file"):
        read_yaml_mapping(tmp_path / "nowhere.yaml", error=OtherError)
    (tmp_path / "empty.yaml").write_text("# nothing\n")
    assert read_yaml_mapping(tmp_path / "empty.yaml", empty_ok=True) == {}


def test_pydantic_errors_name_the_key_with_a_did_you_mean_and_count_the_rest():
    data = {"baud_rat": 57600, "port": 3, "baud_rate": -1}
    with pytest.raises(ValidationError) as info:
        Bus.model_validate(data)
    problems = dict(validation_problems(info.value, data, Bus))
    assert problems["baud_rat"].startswith("unknown key (did you mean 'baud_rate'? allowed: baud_rate, port)")
    assert problems["baud_rate"] == "must be > 0 (got -1)" and problems["port"] == "must be a string (got 3)"
    line = format_validation_error("hw.yaml", info.value, data, Bus, limit=1)
    assert line.startswith("hw.yaml: ") and line.endswith("(and 2 more problem(s))") and "\n" not in line


def test_an_error_line_stays_bounded():
    err = ConfigError("f.yaml", [(f"k{i}", "x" * 1000) for i in range(20)])
    assert len(str(err)) < 5 * 420 + 100 and str(err).endswith("(and 15 more problem(s))")
