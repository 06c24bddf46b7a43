"""Writes a small seed for fuzz_osim from a big OpenSim model (used by scripts/fuzz --update-corpus).

Keeps the ground and the first three bodies of the BodySet (parents come first in OpenSim's files), the
joints that move them with their coordinates and functions, the couplers among their coordinates and
at most two objects of every other set (muscles, markers, ...), so that every layout the reader knows
(2.x/3.x joints inside bodies, 4.x JointSet with offset frames) survives in a few kilobytes. Drops
display geometry. Usage: small_osim.py IN.osim OUT.osim
"""
import sys
import xml.etree.ElementTree as ET

KEPT_BODIES = 3
DROP = {"VisibleObject", "attached_geometry", "GeometrySet", "Appearance"}
MODEL_SETS = {"BodySet", "JointSet", "ConstraintSet"}


def last_part(path):
    return path.strip().rstrip("/").split("/")[-1]


def child_body(joint):
    """The body a 4.x joint moves: its child frame, or the body that frame is offset from."""
    socket = joint.find("socket_child_frame")
    if socket is None:
        socket = joint.find("socket_child_frame_connectee_name")
    name = last_part(socket.text or "") if socket is not None else ""
    for frame in joint.findall("./frames/*"):
        if frame.get("name") == name:
            parent = frame.find("socket_parent")
            if parent is None:
                parent = frame.find("socket_parent_connectee_name")
            if parent is not None:
                return last_part(parent.text or "")
    return name


def shrink_other_sets(element, in_model_set):
    for child in list(element):
        if child.tag in DROP:
            element.remove(child)
        else:
            shrink_other_sets(child, in_model_set or child.tag in MODEL_SETS)
    if element.tag == "objects" and not in_model_set:
        for child in list(element)[2:]:
            element.remove(child)


tree = ET.parse(sys.argv[1])
model = tree.getroot().find("Model")
bodies = model.find("./BodySet/objects")
kept = 0
for body in list(bodies):
    nested_joint = body.find("Joint")
    is_ground = body.get("name") == "ground" or (nested_joint is not None and len(nested_joint) == 0)
    if is_ground:
        continue
    kept += 1
    if kept > KEPT_BODIES:
        bodies.remove(body)
kept_names = {b.get("name") for b in bodies}
joints = model.find("./JointSet/objects")
if joints is not None:
    for joint in list(joints):
        if child_body(joint) not in kept_names:
            joints.remove(joint)
coordinates = {c.get("name") for c in model.iter("Coordinate")}
constraints = model.find("./ConstraintSet/objects")
if constraints is not None:
    for constraint in list(constraints):
        if constraint.tag != "CoordinateCouplerConstraint":
            continue
        names = (constraint.findtext("dependent_coordinate_name") or "").split()
        names += (constraint.findtext("independent_coordinate_names") or "").split()
        if not set(names) <= coordinates:
            constraints.remove(constraint)
shrink_other_sets(tree.getroot(), False)
tree.write(sys.argv[2], encoding="utf-8", xml_declaration=True)
