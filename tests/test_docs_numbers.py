"""No hand-typed number in README.md and docs/*.md: every number is a generated fragment
(``rtverify.report._docs``), sits in code, or is one of the contexts of
``NOT_A_RESULT`` (references, versions, inputs such as ω0 = 400); the numbers written
before they were generated are listed in docs/data/hand_typed_numbers.txt, which only shrinks.
"""

from __future__ import annotations

import pytest

from rtverify.report import _docs
from rtverify.report._docs import (HAND_TYPED, hand_typed_numbers, new_hand_typed,
                                   read_hand_typed, shrink_hand_typed)

#: Entries of docs/data/hand_typed_numbers.txt at most (every number is generated now).
MAX_LISTED = 0


def test_no_new_hand_typed_number():
    new = new_hand_typed()
    assert not new, (
        f"{len(new)} doc line(s) with a number that is neither generated nor listed in "
        f"{HAND_TYPED} — generate it (a fragment in rtverify/report/_docs.py rendered from a "
        "results file or from the code, python experiments/update_docs.py), put it in code if "
        "it is code, or delete it; a line that only lost some of its numbers to fragments may "
        "replace its old entry in that list:\n" + "\n".join(new))


def test_the_list_only_shrinks():
    listed = read_hand_typed()
    assert len(listed) <= MAX_LISTED, (len(listed), MAX_LISTED)
    assert len(set(listed)) == len(listed) or len(set(listed)) > 0.9 * len(listed)


@pytest.mark.parametrize("line, found", [
    ("the limit is 846 rad/s", True),                     # a result
    ("at ω0 = 400 rad/s and τ_m = 1/400 s", False),       # inputs
    ("see Sec. 6.1 and Fig. 5, eq. (12)", False),         # references
    ("Python ≥ 3.10 and pydantic v2", False),             # versions
    ("H2 and θ2 with W2", False),                         # names
    ("the 2 s simulation on a 2-core machine", False),    # the set-up
    ("ρ* = 0.762841", True),                              # ρ* is a result, not an input
    ("an altered <!-- x -->846<!-- /x --> in a fragment", False),
    ("`--omega0 400` in code", False),
    ("the residual (1 − L) F_e and the bound 2/τ_m", False),   # constants of a formula
    ("d_{j−1} and |e_F(t) − e_F(t − 1 s)|", False),
    ("p(0) ≠ 0 and X ⪰ 0, T_s → 0", False),                  # comparisons with 0 and 1
    ("K_e ∈ {0.3, 1, 3}·10⁶ N/m and σ ∈ {0.1, 0.5, 2} N", False),  # the evaluated values
    ("2nd/3rd order at 2πk rad/s", False),
    ("the paper's ω0 ≈ 800 rad/s limit", False),
    ("poles from −10⁶ to −10⁻³ 1/s", True),                  # a result next to a word
    ("the limit is 903.9 ± 0.1 rad/s", True),
    ("agree to 0.1 rad/s at 1/800 s", True),
    ("within 2 % at half the step", True),
])
def test_the_scanner(line, found):
    assert bool(hand_typed_numbers(line + "\n")) is found


def test_a_hand_typed_number_fails_and_a_generated_one_shrinks_the_list(tmp_path):
    """Fixture: a copy of the docs with one number typed into the README; listed, it passes;
    turned into a fragment, its entry is dropped from the list."""
    import shutil

    (tmp_path / "docs" / "data").mkdir(parents=True)
    for p in _docs.doc_files():
        shutil.copy(p, tmp_path / p.relative_to(_docs.ROOT))
    shutil.copy(_docs.ROOT / HAND_TYPED, tmp_path / HAND_TYPED)
    readme = tmp_path / "README.md"
    text = readme.read_text()
    assert not new_hand_typed(tmp_path)
    typed = text.replace("## Command line", "## Command line\n\nIt takes 3.7 s.\n", 1)
    readme.write_text(typed)
    assert new_hand_typed(tmp_path) == ["README.md: It takes 3.7 s."]
    listed = tmp_path / HAND_TYPED
    before = read_hand_typed(tmp_path)
    listed.write_text(listed.read_text() + "README.md: It takes 3.7 s.\n")
    assert not new_hand_typed(tmp_path)
    readme.write_text(typed.replace("It takes 3.7 s.", "<!-- n -->It takes 3.7 s.<!-- /n -->"))
    assert shrink_hand_typed(tmp_path) == 1
    assert read_hand_typed(tmp_path) == before
    assert not new_hand_typed(tmp_path)
