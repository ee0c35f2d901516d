"""The validations of consph runs against exact or model solutions:
:mod:`.sod` (shock tube), :mod:`.sedov` (blast wave), :mod:`.gravity`
(Plummer sphere, polytrope, Evrard collapse), :mod:`.gravity_accuracy`
(tree force errors against the opening criterion). Each has a ``main`` that the
entry points under scripts/validation/ call.
"""
