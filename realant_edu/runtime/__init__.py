"""The real-robot runtime: the paper's four processes over ZeroMQ, for the real and the virtual robot.

=================  ==========================================  =====================================
process            module                                      sockets (bound)
=================  ==========================================  =====================================
control            :mod:`~realant_edu.runtime.control`         PUB telemetry/fault/status, SUB command
pose               :mod:`~realant_edu.runtime.pose`            PUB pose/status
rollout server     :mod:`~realant_edu.runtime.rollout`         REP episode requests, PUB status
training client    :mod:`~realant_edu.runtime.client`          (connects to the rollout server)
virtual world      :mod:`~realant_edu.runtime.virtual_world`   PUB scene, REP reposition (virtual only)
=================  ==========================================  =====================================

Every message is defined in :mod:`~realant_edu.runtime.messages` (msgpack with raw arrays, never
pickle); addresses, CURVE and receiving in :mod:`~realant_edu.runtime.transport`; the env's
``backend="real"`` is :class:`~realant_edu.runtime.real_backend.RealBackend`; episode logs are
:mod:`~realant_edu.runtime.episode_log` (format: ``docs/episode-log.md``); ``realant robot``
(:mod:`~realant_edu.runtime.cli`) starts it all through :mod:`~realant_edu.runtime.supervisor`.
"""
