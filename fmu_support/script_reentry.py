"""What the last line of an FMI 2.0 FMU's slave script does when pythonfmu 0.7.0 runs it again.

At every fmi2Instantiate, pythonfmu 0.7.0's wrapper (its findClass) imports the script module, then
compiles the script and runs it again with the module's dictionary as globals and a fresh dictionary
as locals, and looks among the classes of those locals for the most derived Fmi2Slave subclass. For
each class there it keeps the list of its __mro__ for good (PySequence_List, never released), and it
releases one reference to the module's dictionary that it never took (Py_DECREF of what
PyModule_GetDict lends). So every instantiation made a new slave class that could never be freed
(15 to 25 kB per instantiate/free cycle), and only the references that class's functions hold to
the module's dictionary kept that dictionary from being freed under the module.

`settle_reexecution` runs as the script's last statement. When the script runs as the module (the
import, pythonfmu's build), locals are globals and it does nothing. When the wrapper runs it again,
it leaves in the locals only the slave class, and that is the module's own class (so the new one is
freed), and it holds one more reference to the module's dictionary for the one the wrapper drops.
What an instantiation still leaves behind is the wrapper's list of the slave class's __mro__ and a
few strings: about 1 kB (docs/fmi-notes.md).
"""
from __future__ import annotations

#: One reference to the module's dictionary per re-execution: the one the wrapper releases.
_HELD_FOR_THE_WRAPPER: list[dict] = []


def settle_reexecution(module_globals: dict, namespace: dict, class_name: str) -> None:
    """Called as `settle_reexecution(globals(), locals(), "<slave class>")` at the end of the script."""
    if namespace is module_globals or class_name not in module_globals:
        return                                     # the import itself: nothing to settle
    for name in [name for name, value in namespace.items() if isinstance(value, type)]:
        del namespace[name]                        # the wrapper keeps the __mro__ of every class here
    namespace[class_name] = module_globals[class_name]
    _HELD_FOR_THE_WRAPPER.append(module_globals)
