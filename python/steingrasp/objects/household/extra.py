"""More objects of the categories that already validate: ``household-validation-extra``.

Every choice of issue 26 was made on the household validation categories' objects
``_000``-``_049`` (the members of ``assets/splits/household.json``), and by now each of them has
been looked at. A further choice needs objects no choice has seen. This supplement names the
next :data:`EXTRA_PER_CATEGORY` objects of each **validation** category (``hh_box_050`` ...
``hh_box_099``): the same generators at the same ``PREP_VERSION``, the same evaluation views
(:func:`~.groups.household_evaluation_groups`), and no object of a training or test category.
The committed split file does not change: the supplement is derived from it (its validation
categories and ``per_category``), and runs record its objects as split
``household-validation-extra``, a held-out part like ``household-validation``.
"""

from __future__ import annotations

from .categories import object_id, parse
from .preparation import PREP_VERSION
from .split import family_of, load_household_split

#: Objects per validation category in the supplement (indices ``per_category`` onward).
EXTRA_PER_CATEGORY = 50
#: The supplement's part name, as ``--objects household-validation-extra[:K]`` and in run records.
EXTRA_PART = "validation-extra"


def extra_validation_objects(per_category: int | None = None, path=None) -> list[str]:
    """The supplement's objects, sorted (category-major, index order): the first
    ``per_category`` (default all :data:`EXTRA_PER_CATEGORY`) after the split's own objects of
    each validation category. ValueError for ``per_category`` outside 1-EXTRA_PER_CATEGORY."""
    k = EXTRA_PER_CATEGORY if per_category is None else int(per_category)
    if not 1 <= k <= EXTRA_PER_CATEGORY:
        raise ValueError(f"per_category must be in 1-{EXTRA_PER_CATEGORY}, got {per_category}")
    return _extra_of(load_household_split(path), k)


def _extra_of(split: dict, k: int = EXTRA_PER_CATEGORY) -> list[str]:
    """The first ``k`` supplement objects per validation category of a loaded split."""
    start = int(split["per_category"])
    return sorted(
        object_id(c, start + i) for c in split["categories"]["validation"] for i in range(k)
    )


def household_records(path=None) -> dict[str, dict]:
    """``{id: {category, family, source, ...}}`` of the split's members and of the supplement
    (whose records add ``"part": "validation-extra"``)."""
    split = load_household_split(path)
    records = dict(split["objects"])
    for name in _extra_of(split):
        category = parse(name)[0]
        records[name] = {
            "category": category,
            "family": family_of(category),
            "source": "household",
            "prep_version": PREP_VERSION,
            "part": EXTRA_PART,
        }
    return records


def household_part_of(path=None) -> dict[str, str]:
    """``{id: "household-<part>"}`` for every member and supplement object (the ``split`` a
    run records for its groups)."""
    from .split import PARTS

    d = load_household_split(path)
    out = {o: f"household-{part}" for part in PARTS for o in d[part]}
    out.update({o: f"household-{EXTRA_PART}" for o in _extra_of(d)})
    return out
