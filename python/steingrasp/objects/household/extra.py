"""More objects of the categories that already validate: ``household-validation-extra`` and
``household-validation-extra2``.

Every choice of issue 26 was made on the household validation categories' objects
``_000``-``_049`` (the members of ``assets/splits/household.json``), and by now each of them has
been looked at. A further choice needs objects no choice has seen. Each supplement names the
next :data:`EXTRA_PER_CATEGORY` objects of each **validation** category: the first
(``validation-extra``) ``hh_box_050`` ... ``hh_box_099``, the second (``validation-extra2``,
added once the first was used up) ``hh_box_100`` ... ``hh_box_149``. The same generators at the
same ``PREP_VERSION``, the same evaluation views (:func:`~.groups.household_evaluation_groups`),
and no object of a training or test category. The committed split file does not change: the
supplements are derived from it (its validation categories and ``per_category``), and runs
record their objects as split ``household-validation-extra`` / ``household-validation-extra2``,
held-out parts like ``household-validation``.
"""

from __future__ import annotations

from .categories import object_id, parse
from .preparation import PREP_VERSION
from .split import family_of, load_household_split

#: Objects per validation category in each supplement.
EXTRA_PER_CATEGORY = 50
#: The first supplement's part name, as ``--objects household-validation-extra[:K]`` and in
#: run records.
EXTRA_PART = "validation-extra"
#: Every supplement, in order: ``{part: k}``, its objects the indices ``per_category + k *
#: EXTRA_PER_CATEGORY`` onward of each validation category. Never reorder (names are records).
EXTRA_PARTS = {EXTRA_PART: 0, "validation-extra2": 1}


def extra_validation_objects(
    per_category: int | None = None, path=None, part: str = EXTRA_PART
) -> list[str]:
    """A supplement's objects, sorted (category-major, index order): the first ``per_category``
    (default all :data:`EXTRA_PER_CATEGORY`) of ``part`` (:data:`EXTRA_PARTS`) in each
    validation category. ValueError for ``per_category`` outside 1-EXTRA_PER_CATEGORY or an
    unknown part."""
    k = EXTRA_PER_CATEGORY if per_category is None else int(per_category)
    if not 1 <= k <= EXTRA_PER_CATEGORY:
        raise ValueError(f"per_category must be in 1-{EXTRA_PER_CATEGORY}, got {per_category}")
    if part not in EXTRA_PARTS:
        raise ValueError(f"unknown supplement {part!r}: one of {tuple(EXTRA_PARTS)}")
    return _extra_of(load_household_split(path), part, k)


def _extra_of(split: dict, part: str, k: int = EXTRA_PER_CATEGORY) -> list[str]:
    """The first ``k`` objects of supplement ``part`` per validation category of a loaded split."""
    start = int(split["per_category"]) + EXTRA_PARTS[part] * EXTRA_PER_CATEGORY
    return sorted(
        object_id(c, start + i) for c in split["categories"]["validation"] for i in range(k)
    )


def household_records(path=None) -> dict[str, dict]:
    """``{id: {category, family, source, ...}}`` of the split's members and of the supplements
    (whose records add ``"part": "<supplement>"``)."""
    split = load_household_split(path)
    records = dict(split["objects"])
    for part in EXTRA_PARTS:
        for name in _extra_of(split, part):
            category = parse(name)[0]
            records[name] = {
                "category": category,
                "family": family_of(category),
                "source": "household",
                "prep_version": PREP_VERSION,
                "part": part,
            }
    return records


def household_part_of(path=None) -> dict[str, str]:
    """``{id: "household-<part>"}`` for every member and supplement object (the ``split`` a
    run records for its groups)."""
    from .split import PARTS

    d = load_household_split(path)
    out = {o: f"household-{part}" for part in PARTS for o in d[part]}
    for part in EXTRA_PARTS:
        out.update({o: f"household-{part}" for o in _extra_of(d, part)})
    return out
