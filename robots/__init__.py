"""Robot spec files and URDFs, shipped with udewalk as the package ``udewalk.robot_data``."""
