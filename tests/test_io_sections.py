"""Generated sections of a shared report: each script rewrites only its own part."""

from __future__ import annotations

import pytest

from vcc_mj.io import write_section


def test_sections_are_replaced_in_place_and_the_rest_is_kept(tmp_path):
    p = tmp_path / "perf.md"
    write_section(p, "a", "numbers of A, run 1", title="Report")
    write_section(p, "b", "numbers of B")
    p.write_text(p.read_text() + "\nhand-written text after both\n")
    write_section(p, "a", "numbers of A, run 2\nwith two lines")
    text = p.read_text()
    assert text.startswith("# Report\n")
    assert "run 1" not in text and "run 2\nwith two lines" in text
    # order and the other section and the free text survive
    assert text.index("numbers of A") < text.index("numbers of B") < text.index("hand-written")
    assert text.count("<!-- begin a -->") == 1 and text.count("<!-- end b -->") == 1


def test_unbalanced_markers_are_refused_and_the_file_is_untouched(tmp_path):
    p = tmp_path / "perf.md"
    p.write_text("# R\n<!-- begin a -->\nhalf a section\n")
    with pytest.raises(ValueError, match="unbalanced"):
        write_section(p, "a", "new")
    assert p.read_text() == "# R\n<!-- begin a -->\nhalf a section\n"
