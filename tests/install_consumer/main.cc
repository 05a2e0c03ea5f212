// Links the installed library: loads the installed default robot file, builds the model and the plant, and
// checks one physical fact (upright at rest is an equilibrium) so that a broken install fails.
#include <cmath>
#include <iostream>

#include <scara/model/coupled_model.h>
#include <scara/params/params.h>
#include <scara/plant/plant.h>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const scara::RobotFile file = scara::LoadRobotFile(argv[1]);
  const scara::CoupledModel model(file.model);
  scara::State<double> x = scara::State<double>::Zero();
  x[1] = 1.2;
  const double a = model.Accelerations<double>(x, Eigen::Vector2d::Zero()).norm();
  scara::Plant plant(file.plant.Ideal());
  plant.Reset(x);
  plant.Advance(Eigen::Vector2d::Zero(), 0.01);
  const bool ok = a < 1e-12 && plant.state().norm() - x.norm() < 1e-12;
  std::cout << (ok ? "consumer ok" : "consumer FAILED") << "\n";
  return ok ? 0 : 1;
}
