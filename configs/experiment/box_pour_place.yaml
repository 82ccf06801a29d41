# @package _global_
# A four-state task: pick the object, put it on a box, grasp it again there, pour its content into
# the receiver, put it down on the table. One grasp for all four states; m_a is ranked at the
# start, at each goal state (goal_1: on the box, goal_2: pouring, goal_3: on the table) and summed
# over all states. 250 trials per poured object.
name: box_pour_place
selections: [start, goal_1, goal_2, goal_3, avg, worst, random]
studies:
  - task: multi_step
    steps: [on_box, pour, on_table]
    objects: [pringles, white_cup, soft_scrub]
    receivers: [red_bowl]
