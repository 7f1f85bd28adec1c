"""Groups built from mcaframe's modules: the ARMAR robot (``armar``), the example servo axes
(``example``) and the scenarios run on ARMAR (``scenarios``)."""

from mcaframe.groups.moved_modules import install as _install_moved_modules

_install_moved_modules()
