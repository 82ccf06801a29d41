# @package _global_
# A three-step task: pick the object, pour its content into the receiver, put it down on the table
# at a third place, with one grasp for all three states. 250 trials per poured object; m_a is
# ranked at the start, at each goal (goal_1: pouring, goal_2: put down) and summed over all states.
# A step list is all a new task takes, e.g. steps: [on_box, on_table, pour] (a regrasp follows a
# put-down that is not the last step).
name: pour_and_place
selections: [start, goal_1, goal_2, avg, worst, random]
studies:
  - task: multi_step
    steps: [pour, on_table]
    objects: [pringles, white_cup, soft_scrub]
    receivers: [red_bowl]
