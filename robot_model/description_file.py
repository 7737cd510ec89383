"""The file a robot description is read from: its size bounded, its XML parsed without DTDs or entities.

Shared by the readers (urdf_reader, mjcf_reader, xacro_reader) and by kinematics.tool_frame, which
reads a URDF's fixed links.
"""
from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path
from xml.parsers import expat

from .description import RobotDescriptionError

#: The largest robot description read (bytes): published arm URDFs are tens of KB (meshes are other
#: files), so this bounds the work of a hostile input without refusing any real one.
MAX_DESCRIPTION_BYTES = 16 * 1024 * 1024


def checked_file_size(path: Path, where: str) -> int:
    """The size of the description file, refused when it cannot be read or is over MAX_DESCRIPTION_BYTES."""
    try:
        size = Path(path).stat().st_size
    except OSError as error:
        raise RobotDescriptionError(f"{where}: cannot read the robot description ({error.strerror})") from None
    if size > MAX_DESCRIPTION_BYTES:
        raise RobotDescriptionError(f"{where}: {size} bytes, over the {MAX_DESCRIPTION_BYTES} bytes "
                                    "a robot description may have")
    return size


def description_bytes(path: Path, where: str) -> bytes:
    """The description file's bytes (expat honours the file's own encoding declaration), size checked first."""
    checked_file_size(path, where)
    try:
        return Path(path).read_bytes()
    except OSError as error:
        raise RobotDescriptionError(f"{where}: cannot read the robot description ({error.strerror})") from None


def check_text_length(text: str, where: str) -> None:
    """A description given as text (or expanded from xacro) is refused over MAX_DESCRIPTION_BYTES characters."""
    if len(text) > MAX_DESCRIPTION_BYTES:
        raise RobotDescriptionError(f"{where}: {len(text)} characters, over the {MAX_DESCRIPTION_BYTES} "
                                    "a robot description may have")


def parse_xml(text: str | bytes, where: str) -> ElementTree.Element:
    """The document's root element; a DTD or an entity declaration is refused before it is used.

    pyexpat drives ElementTree's TreeBuilder directly, so that its declaration handlers can refuse.
    """
    builder = ElementTree.TreeBuilder()
    parser = expat.ParserCreate()

    def refuse(*_args: object) -> None:
        raise RobotDescriptionError(f"{where}: document type declarations and entities are refused "
                                    "(a URDF needs neither)")

    parser.StartDoctypeDeclHandler = refuse
    parser.EntityDeclHandler = refuse
    parser.UnparsedEntityDeclHandler = refuse
    parser.ExternalEntityRefHandler = refuse
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(text, True)
    except expat.ExpatError as error:
        raise RobotDescriptionError(f"{where}: not well-formed XML ({expat.errors.messages[error.code]}, "
                                    f"line {error.lineno})") from None
    return builder.close()
