# Published values of Tables 3 and 4, exactly as printed, kept as text so that the printed
# precision (half a unit in the last digit) is known.
# Source: L. Birglen and M. Gouttefarde, "Stiffness of Planar 2-DOF 3-Differential
# Cable-Driven Parallel Robots", CableCon 2019, Mechanisms and Machine Science 74,
# pp. 61-71, doi:10.1007/978-3-030-20751-9_6 (HAL lirmm-02309355), Table 3 (means over the
# WCW of the minimum and maximum stiffness, N/m, and of their ratio) and Table 4 (WCW and WFW
# coverage, % of the area; reproduced here as % of the square [-1, 1]^2, see README).
source: Birglen & Gouttefarde, CableCon 2019, doi:10.1007/978-3-030-20751-9_6, Tables 3 and 4
table3:
  case1: {min: "0.0018", max: "0.0041", ratio: "0.43"}
  case2: {min: "0.0022", max: "0.0086", ratio: "0.31"}
  case3: {min: "0.00074", max: "0.0029", ratio: "0.31"}
  case4: {min: "0.0012", max: "0.0016", ratio: "0.79"}
  case5: {min: "0.0022", max: "0.0086", ratio: "0.31"}
  case6: {min: "0.00074", max: "0.0029", ratio: "0.31"}
table4:  # percent
  case1: {wcw: "37.6", wfw: "29.5"}
  case2: {wcw: "32.4", wfw: "27.3"}
  case3: {wcw: "32.4", wfw: "24.7"}
  case4: {wcw: "33.6", wfw: "22.6"}
  case5: {wcw: "32.4", wfw: "27.3"}
  case6: {wcw: "32.4", wfw: "24.7"}
