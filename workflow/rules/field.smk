# (rules of this stage family are added here)
