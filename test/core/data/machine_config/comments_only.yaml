# a machine file with nothing but comments

# (still empty)
