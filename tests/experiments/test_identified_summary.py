"""The identification summary is generated from the model files, figures as stored."""

import json
import shutil

from drake_cassie.experiments.identified_summary import summary_markdown
from drake_cassie.paths import IDENTIFIED_MODELS_DIR


def test_summary_prints_each_files_figures(tmp_path):
    """A model whose vx fit is set to 12.34 % shows 12.3 in its row; stability and phase too."""
    data = json.loads((IDENTIFIED_MODELS_DIR / "paper_cnn_policy.json").read_text())
    data["channels"][0]["fit_percent"] = 12.34
    data["channels"][0]["summary"]["is_minimum_phase"] = False
    (tmp_path / "synthetic.json").write_text(json.dumps(data))
    shutil.copy(IDENTIFIED_MODELS_DIR / "paper_cnn_policy.json", tmp_path)
    text = summary_markdown(tmp_path)
    fit_rows = text.split("## fit %")[1].split("##")[0]
    assert "| `synthetic` | 12.3 | 55.9 | 85.7 | 65.6 |" in fit_rows
    assert "| `paper_cnn_policy` | 79.7 |" in fit_rows
    phase_rows = text.split("## minimum phase")[1]
    assert "| `synthetic` | no | yes | yes | yes |" in phase_rows
