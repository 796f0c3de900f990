"""Multi-teacher DAgger distillation of the tunnel-class experts into one depth student (paper Eq. 1)."""

from squid.distill.beta import BetaSchedule
from squid.distill.buffer import ClassBalancedChunkBuffer
from squid.distill.dagger import DAgger
from squid.distill.student import StudentPolicy, make_student
from squid.distill.teacher_runs import TeacherError, TeacherSpec, resolve_teachers
from squid.distill.teachers import MultiTeacher, build_multi_teacher, load_teacher

__all__ = [
    "BetaSchedule", "ClassBalancedChunkBuffer", "DAgger", "MultiTeacher", "StudentPolicy", "TeacherError",
    "TeacherSpec", "build_multi_teacher", "load_teacher", "make_student", "resolve_teachers",
]
