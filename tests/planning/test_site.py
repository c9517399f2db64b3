"""The site: floor extent, feeds, home blocks, robot starts (paper §V-A, "Setup")."""

from __future__ import annotations

import pytest

from smac_opt import structures
from smac_opt.errors import InvalidInputError
from smac_opt.lattice import Direction, Face
from smac_opt.planning import FloorExtent, Site
from smac_opt.site import footprint, parse_column


def test_default_site_for_the_pyramid():
    s = structures.pyramid()
    site = Site.default(s, 4)
    assert site.floor == FloorExtent(-1, -1, 10, 10)
    assert site.feeds == ((-1, -1),) and site.homes == ((-1, -1, -1),)
    assert site.robots == 4 and len(set(site.robot_starts)) == 4
    foot = footprint(s)
    for f in site.robot_starts:
        assert f.direction is Direction.PZ and f.cell[2] == -1
        assert (f.cell[0], f.cell[1]) not in foot and (f.cell[0], f.cell[1]) not in site.feeds


def test_starts_are_seeded():
    s = structures.plane()
    assert Site.default(s, 3, seed=5) == Site.default(s, 3, seed=5)
    assert Site.default(s, 3, seed=5) != Site.default(s, 3, seed=6)


def test_several_feeds_and_round_trip():
    s = structures.plane()
    site = Site.default(s, 2, feeds=[(-1, -1), (10, 10)])
    assert site.feeds == ((-1, -1), (10, 10)) and site.homes == ((-1, -1, -1), (10, 10, -1))
    assert Site.from_dict(site.to_dict()) == site


@pytest.mark.parametrize("feed, message", [((3, 3), "inside the structure's footprint"),
                                           ((40, 0), "off the floor")])
def test_bad_feeds(feed, message):
    with pytest.raises(InvalidInputError, match=message):
        Site.default(structures.plane(), 2, feeds=[feed])


def test_bad_sites():
    s = structures.plane(2, 2)
    with pytest.raises(InvalidInputError, match="do not fit"):
        Site.default(s, 12)          # 16 floor columns - 4 footprint - 1 feed = 11 free
    with pytest.raises(InvalidInputError, match="positive integer"):
        Site.default(s, 0)
    site = Site.default(s, 2)
    twin = Site(site.floor, site.feeds, site.homes, (site.robot_starts[0],) * 2)
    with pytest.raises(InvalidInputError, match="same face"):
        twin.validate(s)
    lifted = Site(site.floor, site.feeds, site.homes, (Face((0, 0, 0), Direction.PZ),))
    with pytest.raises(InvalidInputError, match="floor face"):
        lifted.validate(s)
    small = Site(FloorExtent(0, 0, 0, 0), ((5, 5),), (), site.robot_starts)
    with pytest.raises(InvalidInputError, match="does not cover"):
        small.validate(s)


@pytest.mark.parametrize("text", ["1", "a,b", "1,2,3", ""])
def test_parse_column_refuses_junk(text):
    with pytest.raises(InvalidInputError):
        parse_column(text)
    assert parse_column(" -1, 7 ") == (-1, 7)
