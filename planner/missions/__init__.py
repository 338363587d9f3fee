"""Missions: a fleet visits a list of targets through terrain and threats.

``mission`` (the mission file), ``legs`` (3D paths between mission points), ``routes`` (MTSP over
the leg costs, tangents, one curve per vehicle), ``schedule`` (deconfliction by take-off delays),
``plan`` (:func:`plan_mission`), ``planfile`` (:class:`MissionPlan`, ``mission.json``).

    from planner.missions import load_mission, plan_mission
    plan = plan_mission(load_mission("mission.json"), seed=1, jobs=2)
"""

from planner.missions.mission import Mission, Target, generate_mission, load_mission, save_mission
from planner.missions.plan import plan_mission
from planner.missions.planfile import MissionPlan, load_mission_plan

__all__ = [
    "Mission",
    "Target",
    "load_mission",
    "save_mission",
    "generate_mission",
    "plan_mission",
    "MissionPlan",
    "load_mission_plan",
]
