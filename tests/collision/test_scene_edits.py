"""Edits of a scene while others use it: another thread's check, the scene's watchers.

A scene is edited by the user's program while a viewer's thread or a planner checks it,
and it tells its watchers (attached arms, a viewer) of every edit. The oracle is the
scene as edited: once every edit has returned, a check answers for all of them.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

import armature as am
from armature.collision import _scene as scene_module
from tests._shared import PANDA_READY, panda_hand

Q0 = PANDA_READY


@pytest.fixture(scope="module")
def panda():
    return panda_hand()


def test_an_edit_made_while_another_thread_packs_the_scene_is_checked(panda, monkeypatch):
    sc = am.Scene(panda)
    assert not sc.in_collision(Q0)
    sc.add_box("far", (0.1, 0.1, 0.1), np.eye(4))
    sc.remove("far")  # the next check packs the scene again
    real = scene_module.pack
    edits: list[threading.Thread] = []

    def pack_with_an_edit(*args, **kw):
        if not edits:  # the user's program adds a box around the hand meanwhile
            T = panda.fk_all(Q0)["panda_hand"]
            th = threading.Thread(target=sc.add_box, args=("box", (0.3, 0.3, 0.3), T))
            edits.append(th)
            th.start()
            th.join(0.3)  # an unlocked edit is done by now; a locked one waits for the pack
        return real(*args, **kw)

    monkeypatch.setattr(scene_module, "pack", pack_with_an_edit)
    sc.in_collision(Q0)  # packs, racing the edit
    edits[0].join()
    assert "box" in sc.objects
    assert sc.in_collision(Q0), "a pack from before the edit was kept"
    assert {"box"} <= {n for c in sc.contacts(Q0) for n in (c.a, c.b)}


class _Watcher:
    def __init__(self, told: list[int]) -> None:
        self.told = told

    def _scene_changed(self, scene):
        self.told.append(id(self))
        raise am.ControlError("the loop's process died")


def test_every_watcher_is_told_of_an_edit_even_when_one_fails(panda):
    sc = am.Scene(panda)
    told: list[int] = []
    watchers = [_Watcher(told), _Watcher(told)]
    for w in watchers:
        sc._watchers.add(w)
    with pytest.raises(am.ControlError):
        sc.add_sphere("ball", 0.05)
    assert sorted(told) == sorted(id(w) for w in watchers)
    assert "ball" in sc.objects  # the edit is made: the error says who did not get it


def test_touch_links_given_as_one_string_is_refused_by_name(panda):
    sc = am.Scene(panda)
    sc.add_sphere("part", 0.02, panda.fk(Q0))
    with pytest.raises(am.InputError, match="touch_links.*list"):
        sc.attach("part", "panda_hand", Q0, touch_links="panda_leftfinger")
    assert sc.objects == ("part",) and sc.held == {}


class _Counter:
    def __init__(self) -> None:
        self.versions: list[int] = []

    def _scene_changed(self, scene):
        self.versions.append(scene._version)


def test_edits_in_an_editing_block_are_told_once_at_its_end(panda):
    sc = am.Scene(panda)
    w = _Counter()
    sc._watchers.add(w)
    sc.add_sphere("ball", 0.05)
    assert len(w.versions) == 1
    with sc.editing():
        with sc.editing():  # nested: told when the outer one ends
            for i in range(5):
                sc.add_box(f"b{i}", (0.1, 0.1, 0.1), np.eye(4))
        sc.remove("ball")
        assert len(w.versions) == 1 and "ball" not in sc.objects  # checks see the edits
    assert w.versions == [1, 7]  # once, with every edit made
    with pytest.raises(KeyError), sc.editing():
        sc.remove("b0")
        raise KeyError("the user's own error")
    assert w.versions == [1, 7, 8]  # an error in the block still sends what was made
    with sc.editing():
        pass
    assert len(w.versions) == 3  # nothing changed, nothing sent


def test_disallow_checks_a_held_objects_touch_link_again(panda):
    sc = am.Scene(panda)
    sc.add_sphere("part", 0.02, panda.fk_all(Q0)["panda_hand"])
    sc.attach("part", "panda_hand", Q0, touch_links=["panda_leftfinger"])
    assert ("panda_leftfinger", "part") not in sc.pairs
    sc.disallow("part", "panda_leftfinger")  # was silently kept unchecked
    assert ("panda_leftfinger", "part") in sc.pairs
    sc.disallow("panda_hand", "part")  # the holding link too, when asked
    assert ("panda_hand", "part") in sc.pairs
