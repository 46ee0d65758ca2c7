"""Shared robots for the trajectory tests."""

from __future__ import annotations

import functools

import pytest

import armature as am


def chain_urdf(n: int, *, mimic: bool = False, safety: bool = False) -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1 + int(mimic)))
    joints = []
    for i in range(n):
        sc = (
            '<safety_controller k_velocity="10" k_position="5" soft_lower_limit="-1.5"'
            ' soft_upper_limit="1.5"/>'
            if safety
            else ""
        )
        joints.append(
            f'<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
            f'<origin xyz="0 0 0.3"/><axis xyz="{"0 0 1" if i % 2 == 0 else "0 1 0"}"/>'
            f'<limit lower="-2.5" upper="2.5" velocity="{1.0 + 0.25 * i}" effort="10"/>'
            f"{sc}</joint>"
        )
    if mimic:
        joints.append(
            f'<joint name="finger" type="prismatic"><parent link="l{n}"/>'
            f'<child link="l{n + 1}"/><axis xyz="1 0 0"/>'
            '<limit lower="-0.05" upper="0.05" velocity="0.2" effort="1"/>'
            '<mimic joint="j0" multiplier="0.02" offset="0.0"/></joint>'
        )
    return f'<robot name="chain{n}">{links}{"".join(joints)}</robot>'


@functools.cache
def chain(n: int, mimic: bool = False, safety: bool = False) -> am.Robot:
    return am.Robot.from_urdf_string(chain_urdf(n, mimic=mimic, safety=safety))


@pytest.fixture(scope="session")
def make_chain():  # session scope: the robots are immutable
    """Factory fixture: ``make_chain(n, mimic=False, safety=False) -> Robot``."""
    return chain
