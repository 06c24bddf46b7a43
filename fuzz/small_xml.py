"""Writes a small seed for fuzz_controls or fuzz_actuators from a big OpenSim file (used by
scripts/fuzz --update-corpus).

controls: the first four ControlLinear of a ControlSet, each node list (x_nodes, min_nodes,
max_nodes, 1.x nodes) cut to its first three nodes.
actuators: the ForceSet of a model alone (the document's wrapper, the model and its <defaults> kept),
at most two forces of each kind, and forces of the kinds the reader skips (muscles, springs...)
emptied, since only their element and name are read; a ForceSet or ActuatorSet file the same way.
Usage: small_xml.py controls|actuators IN.xml OUT.xml
"""
import sys
import xml.etree.ElementTree as ET

ACTUATORS = {"CoordinateActuator", "GeneralizedForce", "PointActuator", "Force", "TorqueActuator", "Torque"}
NODE_LISTS = {"x_nodes", "min_nodes", "max_nodes", "nodes"}


def top_object(root):
    return root[0] if root.tag == "OpenSimDocument" and len(root) else root


def shrink_controls(root):
    objects = top_object(root).find("objects")
    if objects is None:
        return
    for control in list(objects)[4:]:
        objects.remove(control)
    for control in objects:
        for nodes in control:
            if nodes.tag in NODE_LISTS:
                for node in list(nodes)[3:]:
                    nodes.remove(node)


def shrink_force_set(force_set):
    objects = force_set.find("objects")
    if objects is None:
        return
    per_kind = {}
    for force in list(objects):
        per_kind[force.tag] = per_kind.get(force.tag, 0) + 1
        if per_kind[force.tag] > 2:
            objects.remove(force)
        elif force.tag not in ACTUATORS:
            for child in list(force):
                force.remove(child)


def shrink_actuators(root):
    top = top_object(root)
    if top.tag == "Model":
        for child in list(top):
            if child.tag not in ("ForceSet", "defaults"):
                top.remove(child)
        force_set = top.find("ForceSet")
        if force_set is not None:
            shrink_force_set(force_set)
    else:
        shrink_force_set(top)


kind, source, target = sys.argv[1:4]
tree = ET.parse(source)
{"controls": shrink_controls, "actuators": shrink_actuators}[kind](tree.getroot())
tree.write(target, encoding="utf-8", xml_declaration=True)
