"""The validation supplement: more objects of the validation categories, none of another part."""

import pytest
from steingrasp.cli.datasets import household_members, object_ids
from steingrasp.objects.household.categories import parse
from steingrasp.objects.household.extra import (
    EXTRA_PER_CATEGORY,
    extra_validation_objects,
    household_part_of,
    household_records,
)
from steingrasp.objects.household.split import load_household_split


def test_supplement_is_new_objects_of_validation_categories_only():
    split = load_household_split()
    extra = extra_validation_objects()
    validation = set(split["categories"]["validation"])
    assert len(extra) == EXTRA_PER_CATEGORY * len(validation)
    assert not set(extra) & set(split["objects"])  # none is a member of the frozen split
    assert {parse(n)[0] for n in extra} == validation
    assert min(parse(n)[1] for n in extra) == split["per_category"]


def test_first_k_of_each_category_and_bounds():
    two = extra_validation_objects(2)
    assert len(two) == 2 * len(load_household_split()["categories"]["validation"])
    assert set(two) <= set(extra_validation_objects())
    for bad in (0, EXTRA_PER_CATEGORY + 1):
        with pytest.raises(ValueError, match="per_category"):
            extra_validation_objects(bad)
    with pytest.raises(ValueError, match="unknown supplement"):
        extra_validation_objects(1, part="validation-extra9")


def test_second_supplement_follows_the_first_without_overlap():
    split = load_household_split()
    first, second = extra_validation_objects(), extra_validation_objects(part="validation-extra2")
    assert len(second) == len(first) and not set(first) & set(second)
    assert min(parse(n)[1] for n in second) == split["per_category"] + EXTRA_PER_CATEGORY
    assert max(parse(n)[1] for n in second) == split["per_category"] + 2 * EXTRA_PER_CATEGORY - 1
    records, part_of = household_records(), household_part_of()
    assert {records[n]["part"] for n in second} == {"validation-extra2"}
    assert {part_of[n] for n in second} == {"household-validation-extra2"}
    one = extra_validation_objects(1, part="validation-extra2")
    assert object_ids("household-validation-extra2:1") == one
    assert object_ids("household-validation-extra2:2,-household-validation-extra2:1") == [
        n for n in extra_validation_objects(2, part="validation-extra2") if n not in one
    ]
    assert household_members(one)


def test_records_parts_and_object_sets_name_the_supplement():
    extra = extra_validation_objects(1)
    records, part_of = household_records(), household_part_of()
    assert all(records[n]["part"] == "validation-extra" for n in extra)
    assert {part_of[n] for n in extra} == {"household-validation-extra"}
    assert part_of[load_household_split()["test"][0]] == "household-test"
    assert object_ids("household-validation-extra:1") == extra
    assert household_members(extra)
    with pytest.raises(ValueError, match="household-PART:K"):
        object_ids("household-validation-extra:0")


def test_a_test_category_gets_no_supplement():
    cup = "hh_cup_050"  # cup is a test category: beyond the split's 50 it is no object at all
    with pytest.raises(ValueError, match="not an object of the household split"):
        household_members([cup])
