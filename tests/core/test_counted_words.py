"""The noun agrees with its number wherever the sorties and the days are worded."""

from planner_gui.core.sorties import JobDays
from planner_gui.project.sortie_files import days_words
from planner_gui.textformat import counted


def test_one_is_singular_and_every_other_number_plural():
    assert counted(1, "sortie") == "1 sortie"
    assert counted(0, "sortie") == "0 sorties"
    assert counted(2, "flying day") == "2 flying days"
    assert counted(1.0, "crew day") == "1 crew day"
    assert counted(6.5, "crew day") == "6.5 crew days"
    assert counted(1_200, "line") == "1,200 lines"
    assert counted(3, "box", "boxes") == "3 boxes"
    assert counted(1_234_567.0, "crew day") == "1,234,567 crew days"  # not 1.23457e+06
    assert counted(1.0000001, "crew day") == "1 crew day"  # agreeing with the number as written


def test_the_days_of_a_one_day_job():
    days = JobDays(flying_days=1, days_on_site=2, standby_days=1, crew_days=8.0)
    assert days_words(days) == "1 flying day, 2 days on site, 1 standby day, 8 crew days"
